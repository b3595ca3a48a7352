#pragma once
// The three bounding volumes kept together for a piece of geometry or a subtree.
#include <cullkit/scene/aabb.hpp>
#include <cullkit/scene/obb.hpp>
#include <cullkit/scene/sphere.hpp>

#include <glm/glm.hpp>

#include <span>

namespace cullkit {

/// Sphere, AABB and OBB of the same geometry, in one space.
struct BoundingVolumes {
  Sphere sphere;  ///< Bounding sphere.
  Aabb aabb;      ///< Axis-aligned box.
  Obb obb;        ///< Oriented box.

  /// True when there is no geometry.
  [[nodiscard]] bool empty() const noexcept { return aabb.empty(); }
};

/// All three volumes of a point set: exact AABB, minimal (Welzl) sphere, tight OBB. Non-finite
/// input makes all three NaN (empty() true).
[[nodiscard]] BoundingVolumes bounding_volumes(std::span<const glm::vec3> points);
/// The volumes transformed by an affine matrix (each by its own exact/conservative rule).
[[nodiscard]] BoundingVolumes transform(const BoundingVolumes& v, const glm::mat4& affine);
/// Volumes enclosing both; empty inputs are ignored.
[[nodiscard]] BoundingVolumes merge(const BoundingVolumes& a, const BoundingVolumes& b);

}  // namespace cullkit
