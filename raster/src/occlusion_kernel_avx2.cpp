// AVX2 occlusion tile kernel: one 8-lane row at a time, the same arithmetic as the scalar
// reference (see occlusion_setup.hpp; raster is built with -ffp-contract=off, so no FMA);
// compiled with -mavx2, dispatched at run time.
#include "occlusion_setup.hpp"

#include <immintrin.h>

namespace cullkit::detail {
namespace {

struct V {
  static constexpr int lanes = 8, columns = 8, rows = 1;
  using mask = __m256;
  __m256 v;
  static V splat(float f) noexcept { return {_mm256_set1_ps(f)}; }
  static V row_ramp(float y0) noexcept { return splat(y0); }
  static V ramp(float x0) noexcept {
    return {_mm256_add_ps(_mm256_set1_ps(x0), _mm256_setr_ps(0, 1, 2, 3, 4, 5, 6, 7))};
  }
  static V load(const float* p) noexcept { return {_mm256_loadu_ps(p)}; }
  static mask mask_all() noexcept { return _mm256_castsi256_ps(_mm256_set1_epi32(-1)); }
  void store(float* p) const noexcept { _mm256_storeu_ps(p, v); }
  [[nodiscard]] float reduce_min() const noexcept {
    __m128 a = _mm_min_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    a = _mm_min_ps(a, _mm_movehl_ps(a, a));
    return _mm_cvtss_f32(_mm_min_ss(a, _mm_shuffle_ps(a, a, 1)));
  }
};
inline V operator+(V a, V b) noexcept {
  return {_mm256_add_ps(a.v, b.v)};
}
inline V operator*(V a, V b) noexcept {
  return {_mm256_mul_ps(a.v, b.v)};
}
inline __m256 ge(V a, V b) noexcept {
  return _mm256_cmp_ps(a.v, b.v, _CMP_GE_OQ);
}
inline __m256 gt(V a, V b) noexcept {
  return _mm256_cmp_ps(a.v, b.v, _CMP_GT_OQ);
}
inline __m256 mask_and(__m256 a, __m256 b) noexcept {
  return _mm256_and_ps(a, b);
}
inline __m256 mask_or(__m256 a, __m256 b) noexcept {
  return _mm256_or_ps(a, b);
}
inline V select(__m256 m, V a, V b) noexcept {
  return {_mm256_blendv_ps(b.v, a.v, m)};
}
inline V min(V a, V b) noexcept {
  return {_mm256_min_ps(a.v, b.v)};
}
inline V max(V a, V b) noexcept {
  return {_mm256_max_ps(a.v, b.v)};
}

#include "occlusion_convex_kernel.hpp"
#include "occlusion_tile_kernel.hpp"

}  // namespace

float occlusion_tile_avx2(const OcclusionTriangle& tri, std::uint32_t active_edges, int x0, int y0,
                          float* tile) {
  return occlusion_tile<V>(tri, active_edges, x0, y0, tile);
}

float occlusion_convex_tile_avx2(const OcclusionConvex& cv, std::uint32_t active_edges, int x0, int y0,
                                 float* tile) {
  return occlusion_convex_tile<V>(cv, active_edges, x0, y0, tile);
}

}  // namespace cullkit::detail
