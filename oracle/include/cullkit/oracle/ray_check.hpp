#pragma once
// The ray mix and the agreement rule used to prove our indices against Embree (tests, `cullkit
// rays`, benchmarks): the same seeded rays everywhere, the same tolerance everywhere.
#include <cullkit/oracle/embree_scene.hpp>

#include <cstdint>
#include <span>
#include <vector>

namespace cullkit {

/// Seeded random rays over a triangle set (world space): a quarter from inside the scene box in
/// uniform directions, a quarter from outside aimed at a random point of the box, a quarter aimed
/// at a random point on a random triangle edge or vertex (grazing shared edges), a quarter
/// axis-parallel (through a random triangle point along the axis nearest its normal, from either
/// side; rays lying in a face's plane would be ill-posed).
/// Directions are not normalised; tmin = 0, tmax = infinity. Empty triangle input gives rays
/// through the unit box.
[[nodiscard]] std::vector<Ray> make_ray_mix(std::span<const glm::vec3> positions,
                                            std::span<const std::uint32_t> indices, std::size_t count,
                                            std::uint64_t seed);

/// How one of our closest hits compares with Embree's.
enum class HitAgreement : unsigned char {
  same,      ///< Both miss, or both hit at distances within the tolerance (any triangle: ties on
             ///< shared edges may pick either neighbour).
  edge_tie,  ///< They differ, but only because the ray passes within input rounding of a triangle
             ///< boundary (see compare_hits): both answers are legitimate hits of the same ray.
  mismatch,  ///< A real difference.
};

/// Distance (world units, perpendicular to the ray) within which a float ray-triangle test may
/// legitimately decide either way whether the ray passes inside an edge: 32 float epsilons of the
/// largest coordinate magnitude among the ray origin and the triangle's vertices. The inputs are
/// floats, so the ray's own position is only known to half an ulp of that magnitude; any float
/// test (ours, Embree's) rounds v - origin and its shear/cross products at that scale.
[[nodiscard]] double boundary_uncertainty(const Ray& ray, const glm::vec3& a, const glm::vec3& b,
                                          const glm::vec3& c) noexcept;

/// Where a ray passes relative to a triangle, evaluated in double precision (the float inputs'
/// differences are exact there), in the plane normal to the ray.
struct RayTriangleClearance {
  /// min over the three edges of the ray's signed distance from the projected edge line (world
  /// units, positive inside): >= 0 inside (distance to the nearest edge); < 0 outside, where
  /// -signed_distance is at most the distance to the triangle (offset-edge approximation, which
  /// errs towards "near" at sharp corners).
  double signed_distance;
  bool edge_on;  ///< Some edge is shorter than the uncertainty seen along the ray (edge-on).
};

/// Clearance of `ray` against triangle (a, b, c) (see RayTriangleClearance).
[[nodiscard]] RayTriangleClearance ray_triangle_clearance(const Ray& ray, const glm::vec3& a,
                                                          const glm::vec3& b, const glm::vec3& c) noexcept;

/// Compares our closest hit on `ray` (triangle id or OracleHit::none, parameter t) with Embree's,
/// over the triangles both traced (`positions`, `indices`: 3 per triangle id).
/// same: both miss, or both hit with |t - t'| <= relative_tolerance * max(t, t') + a, where
/// a = 16 ulp of the largest origin coordinate divided by |direction| (positions far from the
/// origin are only that precise, whatever t is); the same triangle also agrees when the two
/// distances differ by less than the plane-crossing uncertainty u / (|d| |cos|) of a grazing ray
/// (u = boundary_uncertainty).
/// edge_tie: the nearer reported hit (the one the other side skipped) passes within u of its
/// triangle's boundary in the plane normal to the ray (or that triangle is edge-on), and the other
/// side's hit, if any, is inside its triangle grown by u. A float test cannot resolve the ray's
/// side of an edge at that distance: the ray's own origin is quantised at the ulp scale, so
/// moving it by one ulp flips the exact answer (tests/oracle/test_embree_scene.cpp shows this on
/// a recorded Embree miss). A real traversal or intersector bug (a skipped hit well inside a
/// triangle, or a phantom hit well outside one) stays a mismatch.
[[nodiscard]] HitAgreement compare_hits(const Ray& ray, const OracleHit& oracle, std::uint32_t triangle,
                                        float t, std::span<const glm::vec3> positions,
                                        std::span<const std::uint32_t> indices,
                                        float relative_tolerance = 1e-4f) noexcept;

}  // namespace cullkit
