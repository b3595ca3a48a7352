#pragma once
// Bounding spheres. Convention: radius < 0 means empty; radius 0 is a single point.
#include <cullkit/scene/aabb.hpp>

#include <glm/glm.hpp>

#include <span>

namespace cullkit {

/// Sphere with centre and radius (same units as the points it bounds).
struct Sphere {
  glm::vec3 center{0.0f};  ///< Centre.
  float radius{-1.0f};     ///< Radius; negative means empty.

  /// True for the empty sphere (negative or NaN radius).
  [[nodiscard]] bool empty() const noexcept { return !(radius >= 0.0f); }
};

/// Fast bounding sphere: Ritter's two-pass sphere, then a few refinement passes that shrink it
/// while keeping every point inside. Within a few percent of minimal; O(n). Empty span: empty.
[[nodiscard]] Sphere sphere_from_points_ritter(std::span<const glm::vec3> points) noexcept;
/// Minimal enclosing sphere (Welzl's algorithm, move-to-front, iterative; expected O(n)).
/// The radius is padded by a relative epsilon so that every input point is inside in float.
[[nodiscard]] Sphere sphere_from_points_welzl(std::span<const glm::vec3> points);
/// Smallest sphere enclosing two spheres (exact).
[[nodiscard]] Sphere merge(const Sphere& a, const Sphere& b) noexcept;
/// Sphere of spheres: an enclosing sphere of every sphere in the span (not always minimal).
[[nodiscard]] Sphere merge(std::span<const Sphere> spheres) noexcept;
/// Sphere transformed by an affine matrix: centre mapped, radius scaled by the largest axis scale
/// (conservative for non-uniform scale and shear).
[[nodiscard]] Sphere transform(const Sphere& s, const glm::mat4& affine) noexcept;
/// True when p lies in the closed ball.
[[nodiscard]] bool contains(const Sphere& s, const glm::vec3& p) noexcept;
/// True when the closed balls share a point.
[[nodiscard]] bool overlaps(const Sphere& a, const Sphere& b) noexcept;
/// True when the closed ball and the closed box share a point.
[[nodiscard]] bool overlaps(const Sphere& s, const Aabb& box) noexcept;
/// Box enclosing the sphere.
[[nodiscard]] Aabb to_aabb(const Sphere& s) noexcept;

}  // namespace cullkit
