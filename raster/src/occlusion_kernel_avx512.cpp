// AVX-512 occlusion tile kernel: two 8-pixel rows per 16-lane vector, the same arithmetic as the
// scalar reference (see occlusion_setup.hpp; raster is built with -ffp-contract=off, so no FMA);
// compiled with -mavx512f, dispatched at run time when cpu_has_avx512().
#include "occlusion_setup.hpp"

// GCC 12's AVX-512 intrinsics build their pass-through operands with _mm512_undefined_ps(),
// which self-initialises (__m512 __Y = __Y) and trips -Wuninitialized where they are inlined.
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>

namespace cullkit::detail {
namespace {

struct V {
  static constexpr int lanes = 16, columns = 8, rows = 2;
  using mask = __mmask16;
  __m512 v;
  static V splat(float f) noexcept { return {_mm512_set1_ps(f)}; }
  static V row_ramp(float y0) noexcept {
    return {
        _mm512_add_ps(_mm512_set1_ps(y0), _mm512_setr_ps(0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1))};
  }
  static V ramp(float x0) noexcept {
    return {
        _mm512_add_ps(_mm512_set1_ps(x0), _mm512_setr_ps(0, 1, 2, 3, 4, 5, 6, 7, 0, 1, 2, 3, 4, 5, 6, 7))};
  }
  static V load(const float* p) noexcept { return {_mm512_loadu_ps(p)}; }
  static mask mask_all() noexcept { return static_cast<__mmask16>(0xFFFF); }
  void store(float* p) const noexcept { _mm512_storeu_ps(p, v); }
  // Minimum of the lanes (exact in any order: no lane is NaN).
  [[nodiscard]] float reduce_min() const noexcept { return _mm512_reduce_min_ps(v); }
};
inline V operator+(V a, V b) noexcept {
  return {_mm512_add_ps(a.v, b.v)};
}
inline V operator*(V a, V b) noexcept {
  return {_mm512_mul_ps(a.v, b.v)};
}
inline __mmask16 ge(V a, V b) noexcept {
  return _mm512_cmp_ps_mask(a.v, b.v, _CMP_GE_OQ);
}
inline __mmask16 gt(V a, V b) noexcept {
  return _mm512_cmp_ps_mask(a.v, b.v, _CMP_GT_OQ);
}
inline __mmask16 mask_and(__mmask16 a, __mmask16 b) noexcept {
  return static_cast<__mmask16>(a & b);
}
inline __mmask16 mask_or(__mmask16 a, __mmask16 b) noexcept {
  return static_cast<__mmask16>(a | b);
}
// a where m is set, else b (as _mm256_blendv_ps(b, a, m) in the AVX2 kernel).
inline V select(__mmask16 m, V a, V b) noexcept {
  return {_mm512_mask_blend_ps(m, b.v, a.v)};
}
inline V min(V a, V b) noexcept {
  return {_mm512_min_ps(a.v, b.v)};
}
inline V max(V a, V b) noexcept {
  return {_mm512_max_ps(a.v, b.v)};
}

#include "occlusion_convex_kernel.hpp"
#include "occlusion_tile_kernel.hpp"

}  // namespace

float occlusion_tile_avx512(const OcclusionTriangle& tri, std::uint32_t active_edges, int x0, int y0,
                            float* tile) {
  return occlusion_tile<V>(tri, active_edges, x0, y0, tile);
}

float occlusion_convex_tile_avx512(const OcclusionConvex& cv, std::uint32_t active_edges, int x0, int y0,
                                   float* tile) {
  return occlusion_convex_tile<V>(cv, active_edges, x0, y0, tile);
}

}  // namespace cullkit::detail
