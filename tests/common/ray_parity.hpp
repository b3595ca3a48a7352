#pragma once
// The tests' independent inside test for closed meshes: ray-crossing parity in double.
#include <cullkit/scene/mesh.hpp>

#include <glm/glm.hpp>

#include "ray_triangle_double.hpp"

#include <cmath>

namespace cullkit::test {

// Crossings of the ray from p along d with the mesh's triangles (double, Moller-Trumbore);
// odd = inside for a closed mesh in general position with respect to the ray.
inline int crossings(const Primitive& m, const glm::dvec3& p, const glm::dvec3& d) {
  int n = 0;
  for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    const glm::dvec3 a(m.positions[m.indices[t]]), b(m.positions[m.indices[t + 1]]),
        c(m.positions[m.indices[t + 2]]);
    if (std::isfinite(ray_triangle(p, d, a, b, c))) ++n;
  }
  return n;
}

}  // namespace cullkit::test
