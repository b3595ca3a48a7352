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
  edge_tie,  ///< They differ, but the hit that the other side did not report lies on a triangle
             ///< edge (a barycentric within edge_tolerance of 0): a ray grazing an edge may
             ///< legitimately touch it or pass it, in float both answers are right.
  mismatch,  ///< A real difference.
};

/// Compares our hit on `ray` (triangle id or OracleHit::none, t, barycentrics u, v of vertices 1
/// and 2) with Embree's. Distances agree when |t - t'| <= relative_tolerance * max(t, t') + a,
/// where a = 16 ulp of the largest origin coordinate divided by |direction| (positions far from
/// the origin are only that precise, whatever t is).
[[nodiscard]] HitAgreement compare_hits(const Ray& ray, const OracleHit& oracle, std::uint32_t triangle,
                                        float t, float u, float v, float relative_tolerance = 1e-4f,
                                        float edge_tolerance = 5e-3f) noexcept;

}  // namespace cullkit
