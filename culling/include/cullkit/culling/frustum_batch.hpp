#pragma once
// Batch frustum classification of flat structure-of-arrays bounds: SSE (4 lanes, baseline
// x86-64) and AVX2 (8 lanes, chosen at run time with cpu_has_avx2()), branchless per lane, with a
// scalar reference that gives bit-identical results (same operations in the same order, no FMA
// contraction).
//
// Per plane and box: dist = n.c + d, r = |n|.e; outside when dist + r + slack < 0, the plane stays
// in the mask when dist - r - slack < 0. Output per box: Containment as a byte.
#include <cullkit/culling/frustum.hpp>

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

/// Which kernel a batch call uses.
enum class SimdPath : std::uint8_t {
  automatic,  ///< AVX2 when cpu_has_avx2(), else SSE.
  scalar,     ///< Reference loop.
  sse,        ///< 4 lanes.
  avx2,       ///< 8 lanes (falls back to SSE when the CPU lacks AVX2).
};

/// Classifies boxes [0, n) against `planes` (all planes), writing Containment bytes into `out`
/// (out.size() >= boxes.size()). Allocates nothing; thread-safe.
void classify_aabbs(const PlaneSet& planes, const AabbSoaView& boxes, std::span<Containment> out,
                    SimdPath path = SimdPath::automatic) noexcept;
/// Classifies spheres into `out` (same rules, r = radius).
void classify_spheres(const PlaneSet& planes, const SphereSoaView& spheres, std::span<Containment> out,
                      SimdPath path = SimdPath::automatic) noexcept;

/// Classifies a subset of boxes given by `ids` (out[k] is the result for box ids[k]).
void classify_aabbs_indexed(const PlaneSet& planes, const AabbSoaView& boxes,
                            std::span<const std::uint32_t> ids, std::span<Containment> out,
                            SimdPath path = SimdPath::automatic) noexcept;

namespace detail {
/// AVX2 kernels (compiled with -mavx2 in their own file; call only when cpu_has_avx2()).
void classify_aabbs_avx2(const PlaneSet& planes, const AabbSoaView& boxes, std::size_t begin, std::size_t end,
                         Containment* out) noexcept;
/// AVX2 sphere kernel.
void classify_spheres_avx2(const PlaneSet& planes, const SphereSoaView& s, std::size_t begin, std::size_t end,
                           Containment* out) noexcept;
/// AVX2 gathered-index box kernel.
void classify_aabbs_indexed_avx2(const PlaneSet& planes, const AabbSoaView& boxes, const std::uint32_t* ids,
                                 std::size_t n, Containment* out) noexcept;
}  // namespace detail

}  // namespace cullkit
