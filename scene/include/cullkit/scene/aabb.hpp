#pragma once
// Axis-aligned bounding box. Convention: closed box [min, max]; the default box is empty
// (min = +inf, max = -inf) so that expanding it by any point gives that point.
// NaN policy: a box built from a point with a NaN coordinate is all-NaN (empty() is true, no
// containment or overlap test passes), never a plausible finite box. See docs/bounds.md.
#include <glm/glm.hpp>

#include <limits>
#include <span>

namespace cullkit {

/// Axis-aligned box [min, max] in whatever space its producer states (usually world units).
struct Aabb {
  glm::vec3 min{std::numeric_limits<float>::infinity()};   ///< Lower corner.
  glm::vec3 max{-std::numeric_limits<float>::infinity()};  ///< Upper corner.

  /// True when the box contains no point (any min > max, or a NaN component).
  [[nodiscard]] bool empty() const noexcept { return !(min.x <= max.x && min.y <= max.y && min.z <= max.z); }
  /// Centre (min + max) / 2; meaningless for an empty box.
  [[nodiscard]] glm::vec3 center() const noexcept { return (min + max) * 0.5f; }
  /// Half extents (max - min) / 2; meaningless for an empty box.
  [[nodiscard]] glm::vec3 half_extents() const noexcept { return (max - min) * 0.5f; }
  /// Edge lengths max - min.
  [[nodiscard]] glm::vec3 size() const noexcept { return max - min; }
  /// Surface area 2(xy + yz + zx); 0 for an empty box (used by the SAH).
  [[nodiscard]] float surface_area() const noexcept;
  /// Volume xyz; 0 for an empty box.
  [[nodiscard]] float volume() const noexcept;
  /// Grows the box to include point p.
  void expand(const glm::vec3& p) noexcept {
    min = glm::min(min, p);
    max = glm::max(max, p);
  }
  /// Grows the box to include box b (an empty b changes nothing).
  void expand(const Aabb& b) noexcept {
    min = glm::min(min, b.min);
    max = glm::max(max, b.max);
  }
};

/// Exact bounding box of a point set (per-axis min and max); empty for an empty span. A NaN
/// coordinate anywhere gives the all-NaN box; infinite coordinates give an infinite extent.
[[nodiscard]] Aabb aabb_from_points(std::span<const glm::vec3> points) noexcept;
/// Smallest box enclosing both boxes.
[[nodiscard]] Aabb merge(const Aabb& a, const Aabb& b) noexcept;
/// Box of boxes: smallest box enclosing every box in the span.
[[nodiscard]] Aabb merge(std::span<const Aabb> boxes) noexcept;
/// AABB of an AABB transformed by an affine matrix (Arvo's method), rounded outward:
/// out_i = t_i + sum_j min/max(m_ij * min_j, m_ij * max_j), then widened by 2^-20 * (|t_i| +
/// sum_j max|m_ij * x_j|) so it also holds every box corner or inner point transformed in float
/// (conservative; tight to ~1e-6 relative). Empty stays empty; the last row is ignored (affine).
[[nodiscard]] Aabb transform(const Aabb& box, const glm::mat4& affine) noexcept;
/// True when p lies in the closed box.
[[nodiscard]] bool contains(const Aabb& box, const glm::vec3& p) noexcept;
/// True when b lies entirely inside a (closed). An empty b is inside any box; a NaN b is not.
[[nodiscard]] bool contains(const Aabb& a, const Aabb& b) noexcept;
/// True when the closed boxes share at least one point (touching counts); false if either is empty.
[[nodiscard]] bool overlaps(const Aabb& a, const Aabb& b) noexcept;
/// Squared distance from p to the box (0 inside, +inf for an empty box).
[[nodiscard]] float distance_squared(const Aabb& box, const glm::vec3& p) noexcept;

}  // namespace cullkit
