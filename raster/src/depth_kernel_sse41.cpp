// SSE4.1 depth kernel: an 8 x 8 block as rows of two 4-lane halves. Same arithmetic as
// depth_block_scalar (bit-identical depth); compiled with -msse4.1, dispatched at run time.
#include "triangle_setup.hpp"

#include <smmintrin.h>

#include <algorithm>

namespace cullkit::detail {
namespace {

inline __m128 depth_pass(DepthCompare c, __m128 z, __m128 d) {
  switch (c) {
    case DepthCompare::less:
      return _mm_cmplt_ps(z, d);
    case DepthCompare::less_equal:
      return _mm_cmple_ps(z, d);
    case DepthCompare::greater:
      return _mm_cmpgt_ps(z, d);
    case DepthCompare::greater_equal:
      return _mm_cmpge_ps(z, d);
    case DepthCompare::equal:
      return _mm_cmpeq_ps(z, d);
    case DepthCompare::not_equal:
      return _mm_cmpneq_ps(z, d);
    case DepthCompare::always:
      return _mm_castsi128_ps(_mm_set1_epi32(-1));
    case DepthCompare::never:
      return _mm_setzero_ps();
  }
  return _mm_setzero_ps();
}

}  // namespace

void depth_tile_sse41(const DepthTri& t, const PixelRect& r, float* depth, int stride, DepthCompare compare,
                      std::uint32_t* counts) {
  const int ys = std::max(r.y0, t.y0 & ~7), ye = std::min(r.y1 - 1, t.y1);
  const int xs = std::max(r.x0, t.x0 & ~7), xe = std::min(r.x1 - 1, t.x1);
  const __m128i lane_lo = _mm_setr_epi32(0, 1, 2, 3);
  const __m128i lane_hi = _mm_setr_epi32(4, 5, 6, 7);
  __m128i a_lo[3], a_hi[3];
  for (int e = 0; e < 3; ++e) {
    const __m128i a = _mm_set1_epi32(t.a[e]);
    a_lo[e] = _mm_mullo_epi32(a, lane_lo);
    a_hi[e] = _mm_mullo_epi32(a, lane_hi);
  }
  const __m128 lane_f_lo = _mm_setr_ps(0, 1, 2, 3);
  const __m128 lane_f_hi = _mm_setr_ps(4, 5, 6, 7);
  const __m128 dzdx = _mm_set1_ps(t.dzdx), dzdy = _mm_set1_ps(t.dzdy), zb = _mm_set1_ps(t.zb);
  const __m128 zmin = _mm_set1_ps(t.zmin), zmax = _mm_set1_ps(t.zmax);
  for (int by = ys; by <= ye; by += 8) {
    const int rows = std::min(8, r.y1 - by);
    for (int bx = xs; bx <= xe; bx += 8) {
      std::int32_t s[3];
      int partial = 0;
      if (!classify_block(t, bx, by, s, partial)) continue;
      const int cols = std::min(8, r.x1 - bx);
      if (cols < 8 || counts != nullptr) {
        depth_block_scalar(t, bx, by, cols, rows, s, partial, depth, stride, compare, counts);
        continue;
      }
      const __m128 fx0 = _mm_set1_ps(float(bx - t.x0));
      const __m128 fx_lo = _mm_add_ps(fx0, lane_f_lo);
      const __m128 fx_hi = _mm_add_ps(fx0, lane_f_hi);
      // Row-invariant part (zb + dzdx * fx), as in plane_depth().
      const __m128 zx_lo = _mm_add_ps(zb, _mm_mul_ps(dzdx, fx_lo));
      const __m128 zx_hi = _mm_add_ps(zb, _mm_mul_ps(dzdx, fx_hi));
      __m128i row_lo[3], row_hi[3];
      for (int e = 0; e < 3; ++e) {
        const __m128i se = _mm_set1_epi32(s[e]);
        row_lo[e] = _mm_add_epi32(se, a_lo[e]);
        row_hi[e] = _mm_add_epi32(se, a_hi[e]);
      }
      for (int dy = std::max(0, t.y0 - by), dy_end = std::min(rows, t.y1 - by + 1); dy < dy_end; ++dy) {
        __m128i out_lo = _mm_setzero_si128(), out_hi = _mm_setzero_si128();
        for (int e = 0; e < 3; ++e) {
          if ((partial & (1 << e)) == 0) continue;
          const __m128i b = _mm_set1_epi32(t.b[e] * dy);
          out_lo = _mm_or_si128(out_lo, _mm_add_epi32(row_lo[e], b));
          out_hi = _mm_or_si128(out_hi, _mm_add_epi32(row_hi[e], b));
        }
        // Sign bit set in any edge value = outside.
        const __m128 in_lo = _mm_castsi128_ps(_mm_cmpgt_epi32(_mm_setzero_si128(), out_lo));
        const __m128 in_hi = _mm_castsi128_ps(_mm_cmpgt_epi32(_mm_setzero_si128(), out_hi));
        if (_mm_movemask_ps(in_lo) == 0xf && _mm_movemask_ps(in_hi) == 0xf) continue;
        const __m128 fy = _mm_set1_ps(float(by + dy - t.y0));
        const __m128 zy = _mm_mul_ps(dzdy, fy);
        __m128 z_lo = _mm_add_ps(zx_lo, zy);
        __m128 z_hi = _mm_add_ps(zx_hi, zy);
        z_lo = _mm_min_ps(zmax, _mm_max_ps(zmin, z_lo));
        z_hi = _mm_min_ps(zmax, _mm_max_ps(zmin, z_hi));
        float* row = depth + std::size_t(by + dy) * std::size_t(stride) + std::size_t(bx);
        const __m128 d_lo = _mm_loadu_ps(row);
        const __m128 d_hi = _mm_loadu_ps(row + 4);
        const __m128 w_lo = _mm_andnot_ps(in_lo, depth_pass(compare, z_lo, d_lo));
        const __m128 w_hi = _mm_andnot_ps(in_hi, depth_pass(compare, z_hi, d_hi));
        _mm_storeu_ps(row, _mm_blendv_ps(d_lo, z_lo, w_lo));
        _mm_storeu_ps(row + 4, _mm_blendv_ps(d_hi, z_hi, w_hi));
      }
    }
  }
}

}  // namespace cullkit::detail
