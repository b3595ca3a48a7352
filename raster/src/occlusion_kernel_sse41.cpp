// SSE4.1 occlusion tile kernel: rows of two 4-lane halves, the same arithmetic as the scalar
// reference (see occlusion_setup.hpp); compiled with -msse4.1, dispatched at run time.
#include "occlusion_setup.hpp"

#include <smmintrin.h>

namespace cullkit::detail {
namespace {

struct V {
  static constexpr int lanes = 4, columns = 4, rows = 1;
  using mask = __m128;
  __m128 v;
  static V splat(float f) noexcept { return {_mm_set1_ps(f)}; }
  static V row_ramp(float y0) noexcept { return splat(y0); }
  static V ramp(float x0) noexcept { return {_mm_add_ps(_mm_set1_ps(x0), _mm_setr_ps(0, 1, 2, 3))}; }
  static V load(const float* p) noexcept { return {_mm_loadu_ps(p)}; }
  static mask mask_all() noexcept { return _mm_castsi128_ps(_mm_set1_epi32(-1)); }
  void store(float* p) const noexcept { _mm_storeu_ps(p, v); }
  [[nodiscard]] float reduce_min() const noexcept {
    const __m128 a = _mm_min_ps(v, _mm_movehl_ps(v, v));
    return _mm_cvtss_f32(_mm_min_ss(a, _mm_shuffle_ps(a, a, 1)));
  }
};
inline V operator+(V a, V b) noexcept {
  return {_mm_add_ps(a.v, b.v)};
}
inline V operator*(V a, V b) noexcept {
  return {_mm_mul_ps(a.v, b.v)};
}
inline __m128 ge(V a, V b) noexcept {
  return _mm_cmpge_ps(a.v, b.v);
}
inline __m128 gt(V a, V b) noexcept {
  return _mm_cmpgt_ps(a.v, b.v);
}
inline __m128 mask_and(__m128 a, __m128 b) noexcept {
  return _mm_and_ps(a, b);
}
inline __m128 mask_or(__m128 a, __m128 b) noexcept {
  return _mm_or_ps(a, b);
}
inline V select(__m128 m, V a, V b) noexcept {
  return {_mm_blendv_ps(b.v, a.v, m)};
}
inline V min(V a, V b) noexcept {
  return {_mm_min_ps(a.v, b.v)};
}
inline V max(V a, V b) noexcept {
  return {_mm_max_ps(a.v, b.v)};
}

#include "occlusion_convex_kernel.hpp"
#include "occlusion_tile_kernel.hpp"

}  // namespace

float occlusion_tile_sse41(const OcclusionTriangle& tri, std::uint32_t active_edges, int x0, int y0,
                           float* tile) {
  return occlusion_tile<V>(tri, active_edges, x0, y0, tile);
}

float occlusion_convex_tile_sse41(const OcclusionConvex& cv, std::uint32_t active_edges, int x0, int y0,
                                  float* tile) {
  return occlusion_convex_tile<V>(cv, active_edges, x0, y0, tile);
}

}  // namespace cullkit::detail
