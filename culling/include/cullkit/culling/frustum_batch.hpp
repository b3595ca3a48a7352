#pragma once
// Batch frustum classification of flat structure-of-arrays bounds: SSE (4 lanes, baseline
// x86-64, so SimdLevel::sse41 needs only SSE2 here) and AVX2 (8 lanes, for SimdLevel::best and
// avx2 when cpu_has_avx2()), branchless per lane, with a scalar reference that gives
// bit-identical results (same operations in the same order, no FMA contraction).
//
// Per plane and box: dist = n.c + d, r = |n|.e; outside when dist + r + slack < 0, the plane stays
// in the mask when dist - r - slack < 0. Output per box: Containment as a byte.
#include <cullkit/culling/frustum.hpp>
#include <cullkit/scene/simd_level.hpp>

#include <cstddef>
#include <cstdint>
#include <span>

namespace cullkit {

/// Flat boxes in centre/half-extent SoA form; every span has the same length.
struct AabbSoaView {
  std::span<const float> cx, cy, cz;  ///< Centres (world units).
  std::span<const float> ex, ey, ez;  ///< Half extents (>= 0; negative marks an empty box).
  /// Number of boxes.
  [[nodiscard]] std::size_t size() const noexcept { return cx.size(); }
};

/// Flat spheres in SoA form.
struct SphereSoaView {
  std::span<const float> x, y, z;  ///< Centres (world units).
  std::span<const float> radius;   ///< Radii (negative = empty).
  /// Number of spheres.
  [[nodiscard]] std::size_t size() const noexcept { return x.size(); }
};

/// Classifies boxes [0, n) against `planes` (all planes), writing Containment bytes into `out`
/// (out.size() >= boxes.size()). Allocates nothing; thread-safe.
void classify_aabbs(const PlaneSet& planes, const AabbSoaView& boxes, std::span<Containment> out,
                    SimdLevel simd = SimdLevel::best) noexcept;
/// Classifies spheres into `out` (same rules, r = radius).
void classify_spheres(const PlaneSet& planes, const SphereSoaView& spheres, std::span<Containment> out,
                      SimdLevel simd = SimdLevel::best) noexcept;

/// Classifies a subset of boxes given by `ids` (out[k] is the result for box ids[k]).
void classify_aabbs_indexed(const PlaneSet& planes, const AabbSoaView& boxes,
                            std::span<const std::uint32_t> ids, std::span<Containment> out,
                            SimdLevel simd = SimdLevel::best) noexcept;

}  // namespace cullkit
