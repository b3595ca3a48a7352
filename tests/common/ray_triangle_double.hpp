#pragma once
// The tests' exact reference for a ray against one triangle: Moller-Trumbore in double.
#include <glm/glm.hpp>

#include <limits>

namespace cullkit::test {

// Two-sided ray/triangle test in double (Moller-Trumbore, 1997): the hit parameter t > 0 of
// o + t d, or +infinity on a miss (or a degenerate triangle).
inline double ray_triangle(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& a, const glm::dvec3& b,
                           const glm::dvec3& c) {
  const glm::dvec3 e1 = b - a, e2 = c - a;
  const glm::dvec3 p = glm::cross(d, e2);
  const double det = glm::dot(e1, p);
  if (det == 0.0) return std::numeric_limits<double>::infinity();
  const glm::dvec3 s = o - a;
  const double u = glm::dot(s, p) / det;
  if (u < 0.0 || u > 1.0) return std::numeric_limits<double>::infinity();
  const glm::dvec3 q = glm::cross(s, e1);
  const double v = glm::dot(d, q) / det;
  if (v < 0.0 || u + v > 1.0) return std::numeric_limits<double>::infinity();
  const double t = glm::dot(e2, q) / det;
  return t > 0.0 ? t : std::numeric_limits<double>::infinity();
}

}  // namespace cullkit::test
