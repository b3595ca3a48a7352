#pragma once
// What the inner-occluder builders (inner_box.cpp, inner_polytope.cpp) share: the checked extent
// of a closed triangle mesh and its winding number about a point.
#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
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

// The triangles' bounding box, the mean of their corners and the margin of separation tests
// (1e-6 of the largest coordinate magnitude: far above the rounding of double arithmetic on float
// inputs, about 1e-15 relative, and of vertices rounded to float, 2^-24 relative per coordinate).
struct SolidExtent {
  glm::dvec3 lo, hi, mean;
  double margin;
  std::span<const std::uint32_t> indices;  // the whole triangles of the input
};

// nullopt for no triangle, an index out of range, a non-finite position or a flat box.
[[nodiscard]] inline std::optional<SolidExtent> solid_extent(std::span<const glm::vec3> positions,
                                                             std::span<const std::uint32_t> indices) {
  const std::size_t triangles = indices.size() / 3;
  if (triangles == 0 || positions.empty()) return std::nullopt;
  SolidExtent e{glm::dvec3(std::numeric_limits<double>::infinity()),
                glm::dvec3(-std::numeric_limits<double>::infinity()), glm::dvec3(0.0), 0.0,
                indices.first(3 * triangles)};
  for (const std::uint32_t i : e.indices) {
    if (i >= positions.size()) return std::nullopt;
    const glm::dvec3 p(positions[i]);
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return std::nullopt;
    e.lo = glm::min(e.lo, p), e.hi = glm::max(e.hi, p);
    e.mean += p;
  }
  e.mean /= static_cast<double>(3 * triangles);
  const glm::dvec3 half = (e.hi - e.lo) * 0.5;
  if (!(std::min({half.x, half.y, half.z}) > 0.0)) return std::nullopt;  // flat: no volume
  e.margin = 1e-6 * std::max({std::abs(e.lo.x), std::abs(e.lo.y), std::abs(e.lo.z), std::abs(e.hi.x),
                              std::abs(e.hi.y), std::abs(e.hi.z)});
  return e;
}

}  // namespace cullkit::detail
