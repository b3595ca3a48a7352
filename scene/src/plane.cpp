// Planes and the classification of bounding volumes against them.
#include <cullkit/scene/plane.hpp>

#include <cmath>

namespace cullkit {

Plane plane_from_point_normal(const glm::vec3& point, const glm::vec3& normal) noexcept {
  return Plane{normal, -glm::dot(normal, point)};
}

Plane plane_from_points(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) noexcept {
  return normalize(plane_from_point_normal(a, glm::cross(b - a, c - a)));
}

Plane normalize(const Plane& p) noexcept {
  const float len = glm::length(p.normal);
  if (!(len > 0.0f)) return p;
  return Plane{p.normal / len, p.d / len};
}

PlaneSide classify(const Plane& plane, const Aabb& box) noexcept {
  // The p-vertex is the corner farthest along the normal, the n-vertex the nearest one; both are
  // evaluated exactly like a corner would be, so the answer equals the all-corner test.
  if (box.empty()) return PlaneSide::straddling;  // Empty or NaN: never a confident answer.
  const glm::vec3& n = plane.normal;
  const glm::vec3 p_vertex(n.x >= 0.0f ? box.max.x : box.min.x, n.y >= 0.0f ? box.max.y : box.min.y,
                           n.z >= 0.0f ? box.max.z : box.min.z);
  const glm::vec3 n_vertex(n.x >= 0.0f ? box.min.x : box.max.x, n.y >= 0.0f ? box.min.y : box.max.y,
                           n.z >= 0.0f ? box.min.z : box.max.z);
  if (plane.distance(n_vertex) >= 0.0f) return PlaneSide::inside;
  if (plane.distance(p_vertex) < 0.0f) return PlaneSide::outside;
  return PlaneSide::straddling;
}

PlaneSide classify(const Plane& plane, const Sphere& sphere) noexcept {
  if (sphere.empty()) return PlaneSide::straddling;
  const float s = plane.distance(sphere.center);
  if (s >= sphere.radius) return PlaneSide::inside;
  if (s < -sphere.radius) return PlaneSide::outside;
  return PlaneSide::straddling;
}

PlaneSide classify(const Plane& plane, const Obb& box) noexcept {
  if (box.empty()) return PlaneSide::straddling;
  // Projected radius of the box onto the normal: sum_i h_i |n . a_i|.
  const float r = box.half_extents.x * std::abs(glm::dot(plane.normal, box.axes[0])) +
                  box.half_extents.y * std::abs(glm::dot(plane.normal, box.axes[1])) +
                  box.half_extents.z * std::abs(glm::dot(plane.normal, box.axes[2]));
  const float s = plane.distance(box.center);
  if (s - r >= 0.0f) return PlaneSide::inside;
  if (s + r < 0.0f) return PlaneSide::outside;
  return PlaneSide::straddling;
}

}  // namespace cullkit
