// The sphere, AABB and OBB of one piece of geometry, built, transformed and merged together.
#include <cullkit/scene/bounds.hpp>

namespace cullkit {

BoundingVolumes bounding_volumes(std::span<const glm::vec3> points) {
  BoundingVolumes v;
  v.aabb = aabb_from_points(points);
  v.sphere = sphere_from_points_welzl(points);
  v.obb = obb_from_points(points);
  return v;
}

BoundingVolumes transform(const BoundingVolumes& v, const glm::mat4& affine) {
  BoundingVolumes out;
  out.aabb = transform(v.aabb, affine);
  out.sphere = transform(v.sphere, affine);
  out.obb = transform(v.obb, affine);
  return out;
}

BoundingVolumes merge(const BoundingVolumes& a, const BoundingVolumes& b) {
  if (b.empty()) return a;
  if (a.empty()) return b;
  BoundingVolumes out;
  out.aabb = merge(a.aabb, b.aabb);
  out.sphere = merge(a.sphere, b.sphere);
  out.obb = merge(a.obb, b.obb);
  return out;
}

}  // namespace cullkit
