#pragma once
// Oriented bounding boxes: centre, three orthonormal axes (columns of `axes`), half extents.
#include <cullkit/scene/aabb.hpp>

#include <glm/glm.hpp>

#include <array>
#include <span>

namespace cullkit {

/// Oriented box {centre + axes * t : |t_i| <= half_extents_i}. An empty OBB has a negative
/// half extent.
struct Obb {
  glm::vec3 center{0.0f};               ///< Centre.
  glm::mat3 axes{1.0f};                 ///< Orthonormal, right-handed axes as columns.
  glm::vec3 half_extents{-1.0f};        ///< Half extent along each axis; negative = empty.

  /// True for the empty box.
  [[nodiscard]] bool empty() const noexcept {
    return !(half_extents.x >= 0.0f && half_extents.y >= 0.0f && half_extents.z >= 0.0f);
  }
  /// Volume 8 * hx * hy * hz (0 when empty).
  [[nodiscard]] float volume() const noexcept;
};

/// The eight corners of a box (index bit i selects -/+ along axis i).
[[nodiscard]] std::array<glm::vec3, 8> corners(const Obb& box) noexcept;
/// The eight corners of an axis-aligned box (same bit order).
[[nodiscard]] std::array<glm::vec3, 8> corners(const Aabb& box) noexcept;
/// OBB equal to an AABB (identity axes).
[[nodiscard]] Obb obb_from_aabb(const Aabb& box) noexcept;
/// Tight OBB of a point set: PCA start, refined by DiTO-style extremal directions and a local
/// orientation search; within 10% of the minimum volume on typical sets. Empty span: empty.
[[nodiscard]] Obb obb_from_points(std::span<const glm::vec3> points);
/// OBB of OBBs: a tight OBB of all their corners.
[[nodiscard]] Obb merge(const Obb& a, const Obb& b);
/// OBB under an affine matrix. Exact for rotation, translation and (non-)uniform scale along the
/// box axes; for shear the result encloses the transformed parallelepiped.
[[nodiscard]] Obb transform(const Obb& box, const glm::mat4& affine) noexcept;
/// True when p lies in the closed box.
[[nodiscard]] bool contains(const Obb& box, const glm::vec3& p) noexcept;
/// Separating-axis test (15 axes, with epsilon for parallel edges): true when the boxes overlap.
[[nodiscard]] bool overlaps(const Obb& a, const Obb& b) noexcept;
/// Box enclosing the OBB.
[[nodiscard]] Aabb to_aabb(const Obb& box) noexcept;

}  // namespace cullkit
