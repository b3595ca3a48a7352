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
  glm::vec3 center{0.0f};         ///< Centre.
  glm::mat3 axes{1.0f};           ///< Orthonormal, right-handed axes as columns.
  glm::vec3 half_extents{-1.0f};  ///< Half extent along each axis; negative = empty.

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
/// Each candidate axis gets the exact minimum-area rectangle of the projected points (2D hull,
/// a side on a hull edge). Every input point passes contains() exactly. Non-finite input gives
/// a NaN box (empty() true). O(n) passes plus a search on <= ~50 working points (0.1-0.2 ms).
[[nodiscard]] Obb obb_from_points(std::span<const glm::vec3> points);
/// The smallest OBB of a point set with one axis along `axis` (any length): the exact
/// minimum-area rectangle of the points projected on the perpendicular plane (2D hull and
/// rotating calipers), O(n log n) with no orientation search, for many small sets (a cluster's
/// box about its mean normal). A zero or non-finite axis falls back to the PCA and exact-rectangle
/// candidates. The same containment guarantee and non-finite handling as obb_from_points.
[[nodiscard]] Obb obb_around_axis(std::span<const glm::vec3> points, const glm::vec3& axis);
/// OBB of OBBs: a tight OBB of all their corners (fast search: the inputs' axes, PCA and their
/// exact 2D rectangles; no local search). Empty inputs are ignored. Encloses both exactly.
[[nodiscard]] Obb merge(const Obb& a, const Obb& b);
/// OBB under an affine matrix. Exact for rotation, translation and (non-)uniform scale along the
/// box axes; for shear the result encloses the transformed parallelepiped. Half edges e_i = M a_i h_i;
/// the frame is Gram-Schmidt of the e_i (smallest of the 6 orders), half extents sum_i |a'_k . e_i|,
/// padded by 8 ulp plus 2 ulp of |centre|. Mirrors keep the axes right-handed.
[[nodiscard]] Obb transform(const Obb& box, const glm::mat4& affine) noexcept;
/// True when p lies in the closed box.
[[nodiscard]] bool contains(const Obb& box, const glm::vec3& p) noexcept;
/// Separating-axis test (15 axes, with epsilon for parallel edges): true when the boxes overlap.
/// Touching boxes overlap (closed); the epsilon (1e-6 on |R_ij| plus 8 ulp of the scale) makes
/// near-touching pairs report overlap, never a false separation. False if either is empty.
[[nodiscard]] bool overlaps(const Obb& a, const Obb& b) noexcept;
/// Box enclosing the OBB: centre +- sum_i |a_i| h_i, padded by 4 ulp so every corner is inside.
[[nodiscard]] Aabb to_aabb(const Obb& box) noexcept;

}  // namespace cullkit
