#pragma once
// Test support (not installed): closed meshes the inner-occluder tests share.
#include <cullkit/scene/mesh.hpp>
#include <cullkit/scene/mesh_generators.hpp>

#include <algorithm>
#include <cmath>

namespace cullkit::test {

// A star-shaped, non-convex closed mesh: the unit sphere with r = 1 + 0.35 sin(3 phi) sin(2 theta).
inline Primitive bumpy_sphere() {
  Primitive m = make_uv_sphere(1.0f, 64, 32);
  for (glm::vec3& v : m.positions) {
    const float phi = std::atan2(v.z, v.x), theta = std::acos(std::clamp(v.y, -1.0f, 1.0f));
    v *= 1.0f + 0.35f * std::sin(3.0f * phi) * std::sin(2.0f * theta);
  }
  return m;
}

// Two unit spheres 5 apart along x in one mesh: both centres (box, mean) lie between them.
inline Primitive two_spheres() {
  Primitive two = make_uv_sphere(1.0f, 16, 8);
  const Primitive b = two;
  const auto base = static_cast<std::uint32_t>(two.positions.size());
  for (const glm::vec3& v : b.positions) two.positions.push_back(v + glm::vec3(5.0f, 0.0f, 0.0f));
  for (std::uint32_t i : b.indices) two.indices.push_back(i + base);
  return two;
}

}  // namespace cullkit::test
