#pragma once
// Bounding spheres. Convention: radius < 0 means empty; radius 0 is a single point.
// Constructors reject non-finite input: any NaN or Inf coordinate gives a NaN sphere (empty() is
// true). Every sphere built from points contains each input point under contains(), bit for bit:
// the final radius is measured with contains()'s own expression and padded by 4 ulp.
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
/// while keeping every point inside. Typically 2-10% above minimal (8.3% worst on the test sets);
/// O(n), 8 streaming passes. Empty span: empty.
[[nodiscard]] Sphere sphere_from_points_ritter(std::span<const glm::vec3> points) noexcept;
/// Minimal enclosing sphere (Welzl's algorithm, move-to-front, iterative; expected O(n)).
/// The radius is padded by a relative epsilon so that every input point is inside in float.
/// Runs in double on a seeded shuffle (deterministic); recursion only over the support set
/// (depth <= 4). Degenerate supports (collinear, coplanar) fall back to the smallest ball of the
/// support points. Allocates O(n) scratch.
[[nodiscard]] Sphere sphere_from_points_welzl(std::span<const glm::vec3> points);
/// Smallest sphere enclosing two spheres (exact): the larger one when nested, else radius
/// (d + ra + rb) / 2 on the line of centres; padded by 4 ulp. Empty inputs are ignored.
[[nodiscard]] Sphere merge(const Sphere& a, const Sphere& b) noexcept;
/// Sphere of spheres: an enclosing sphere of every sphere in the span (not always minimal; pairwise
/// merges in order).
[[nodiscard]] Sphere merge(std::span<const Sphere> spheres) noexcept;
/// Sphere transformed by an affine matrix: centre mapped, radius scaled by the largest axis scale
/// (conservative for non-uniform scale and shear). The scale is the largest column length of the
/// 3x3 part when the columns are orthogonal (rotation times scale: tight); with shear it is
/// min(Frobenius norm, sqrt(||M||_1 ||M||_inf)), an upper bound of the spectral norm.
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
