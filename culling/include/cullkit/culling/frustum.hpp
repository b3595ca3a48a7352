#pragma once
// View frusta and convex plane sets, and the conservative classification of bounding volumes
// against them.
//
// Planes (Gribb-Hartmann): with clip = M * (x, 1) and rows r0..r3 of M, a point is inside the
// clip volume when -w <= x_c <= w, -w <= y_c <= w and the depth range holds. Each inequality is a
// plane (r3 +- r_i) . (x, 1) >= 0; the planes are normalised so that dot(n, x) + d is a distance
// in world units. Depth conventions (DepthConvention, <cullkit/scene/depth_convention.hpp>):
// standard NDC z in [-1, 1] (near: r3 + r2, far: r3 - r2) and reversed-Z z in [0, 1] with near at
// 1 (near: r3 - r2, far: r2). A plane whose normal is (nearly) zero, e.g. the far plane of an
// infinite projection, is dropped.
//
// Conservativeness: a volume is called `outside` only when it lies strictly behind one plane by
// more than a rounding slack (slack = 1e-5 * (1 + |d|) world units per plane), and `inside` only
// when it lies in front of every plane by more than that slack. Rounding can therefore only turn
// an answer into `intersecting`, never hide a visible volume. Empty volumes are `outside`.
#include <cullkit/scene/aabb.hpp>
#include <cullkit/scene/depth_convention.hpp>
#include <cullkit/scene/obb.hpp>
#include <cullkit/scene/sphere.hpp>
#include <cullkit/spatial/query.hpp>  // Containment, PlaneMask (shared with the spatial indices)

#include <glm/glm.hpp>

#include <array>
#include <cstdint>
#include <span>

namespace cullkit {

/// Up to max_planes normalised planes n.x + d >= 0 (inside), with a rounding slack per plane.
/// Frusta from matrices use the order left, right, bottom, top, near, far.
struct PlaneSet {
  static constexpr int max_planes = 24;        ///< Capacity (portal frusta add edge planes).
  std::array<glm::vec4, max_planes> planes{};  ///< (n.x, n.y, n.z, d), |n| = 1.
  std::array<float, max_planes> slack{};       ///< Rounding slack per plane (world units).
  int count{0};                                ///< Planes in use.

  /// Mask with one bit per plane in use.
  [[nodiscard]] PlaneMask full_mask() const noexcept {
    return count >= 32 ? ~PlaneMask{0} : ((PlaneMask{1} << count) - 1u);
  }
  /// Appends plane (n, d) (normalised here; slack from |d|). False when full or |n| ~ 0.
  bool add(const glm::vec4& plane) noexcept;
  /// Signed distance of a point to plane i (world units).
  [[nodiscard]] float distance(int i, const glm::vec3& p) const noexcept {
    return glm::dot(glm::vec3(planes[static_cast<std::size_t>(i)]), p) +
           planes[static_cast<std::size_t>(i)].w;
  }
};

/// Index of the near plane in a frustum built by frustum_from_matrix().
inline constexpr int frustum_near_plane = 4;

/// The frustum of a view-projection matrix (planes in world space when M = P * V; in model space
/// when M = P * V * Model). Order: left, right, bottom, top, near, [far]; the far plane is dropped
/// when degenerate (infinite far). Non-finite matrices give an empty set with count = 0 and
/// `ok` false.
[[nodiscard]] PlaneSet frustum_from_matrix(const glm::mat4& view_projection,
                                           DepthConvention depth = DepthConvention::standard,
                                           bool* ok = nullptr) noexcept;

/// Classification state for plane coherency (Assarsson and Moller, "Optimized view frustum
/// culling algorithms for bounding boxes", 2000): the plane that last rejected this volume is
/// tried first next time. Caller-owned, one byte per object or node.
using CoherencyHint = std::uint8_t;

/// Classifies a sphere. `mask` in: planes to test (plane masking, Assarsson-Moller: a parent fully
/// inside plane i cleared bit i);
/// out: planes the sphere still straddles (pass it to the children). `hint` (may be null) is
/// read and, on rejection, updated with the rejecting plane.
[[nodiscard]] Containment classify(const PlaneSet& planes, const Sphere& sphere, PlaneMask& mask,
                                   CoherencyHint* hint = nullptr) noexcept;
/// Classifies an AABB with the n-/p-vertex test (centre/extent form, exact up to the slack).
[[nodiscard]] Containment classify(const PlaneSet& planes, const Aabb& box, PlaneMask& mask,
                                   CoherencyHint* hint = nullptr) noexcept;
/// Classifies an OBB by its projected radius r = sum_i h_i |n . a_i|.
[[nodiscard]] Containment classify(const PlaneSet& planes, const Obb& box, PlaneMask& mask,
                                   CoherencyHint* hint = nullptr) noexcept;

/// Convenience forms testing every plane without coherency.
[[nodiscard]] Containment classify(const PlaneSet& planes, const Sphere& sphere) noexcept;
/// AABB against all planes.
[[nodiscard]] Containment classify(const PlaneSet& planes, const Aabb& box) noexcept;
/// OBB against all planes.
[[nodiscard]] Containment classify(const PlaneSet& planes, const Obb& box) noexcept;

/// True when the point is inside every plane (distance >= -slack).
[[nodiscard]] bool contains(const PlaneSet& planes, const glm::vec3& p) noexcept;

}  // namespace cullkit
