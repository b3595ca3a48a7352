#pragma once
// The winding number of a closed triangle mesh about a point, shared by the inner-occluder
// builders (inner_box.cpp, inner_polytope.cpp).
#include <glm/glm.hpp>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <span>

namespace cullkit::detail {

// Solid angle of triangle (a, b, c) seen from the origin (Van Oosterom and Strackee 1983).
[[nodiscard]] inline double solid_angle(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  const double la = glm::length(a), lb = glm::length(b), lc = glm::length(c);
  const double num = glm::dot(a, glm::cross(b, c));
  const double den = la * lb * lc + glm::dot(a, b) * lc + glm::dot(b, c) * la + glm::dot(c, a) * lb;
  return 2.0 * std::atan2(num, den);
}

// The winding number of the triangles (positions, indices: in range, checked by the caller)
// about o: the solid angles summed in double over 4 pi, an integer to far better than 0.5 for a
// closed oriented mesh when o lies off its surface by more than the rounding.
[[nodiscard]] inline double winding_number(std::span<const glm::vec3> positions,
                                           std::span<const std::uint32_t> indices, const glm::dvec3& o) {
  double sum = 0.0;
  for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
    sum += solid_angle(glm::dvec3(positions[indices[t]]) - o, glm::dvec3(positions[indices[t + 1]]) - o,
                       glm::dvec3(positions[indices[t + 2]]) - o);
  }
  return sum / (4.0 * std::numbers::pi);
}

}  // namespace cullkit::detail
