// AVX2 depth kernel: one 8-lane register per block row. Same arithmetic as depth_block_scalar
// (bit-identical depth); compiled with -mavx2, dispatched at run time with cpu_has_avx2().
#include "triangle_setup.hpp"

#include <immintrin.h>

#include <algorithm>

namespace cullkit::detail {
namespace {

inline __m256 depth_pass(DepthCompare c, __m256 z, __m256 d) {
  switch (c) {
    case DepthCompare::less:
      return _mm256_cmp_ps(z, d, _CMP_LT_OQ);
    case DepthCompare::less_equal:
      return _mm256_cmp_ps(z, d, _CMP_LE_OQ);
    case DepthCompare::greater:
      return _mm256_cmp_ps(z, d, _CMP_GT_OQ);
    case DepthCompare::greater_equal:
      return _mm256_cmp_ps(z, d, _CMP_GE_OQ);
    case DepthCompare::equal:
      return _mm256_cmp_ps(z, d, _CMP_EQ_OQ);
    case DepthCompare::not_equal:
      return _mm256_cmp_ps(z, d, _CMP_NEQ_UQ);
    case DepthCompare::always:
      return _mm256_castsi256_ps(_mm256_set1_epi32(-1));
    case DepthCompare::never:
      return _mm256_setzero_ps();
  }
  return _mm256_setzero_ps();
}

}  // namespace

namespace {

// One triangle into one tile, with the depth compare fixed at compile time so the row loop has
// no switch. Edges that do not cross a block contribute zero (their sign bit stays clear), so
// the row loop has no per-edge branch either; edge values step by b per row in exact int32.
template <DepthCompare Compare>
void depth_tile(const DepthTri& t, const PixelRect& r, float* depth, int stride) {
  const int ys = std::max(r.y0, t.y0 & ~7), ye = std::min(r.y1 - 1, t.y1);
  const int xs = std::max(r.x0, t.x0 & ~7), xe = std::min(r.x1 - 1, t.x1);
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  __m256i a_lane[3];
  for (int e = 0; e < 3; ++e) a_lane[e] = _mm256_mullo_epi32(_mm256_set1_epi32(t.a[e]), lane);
  const __m256 lane_f = _mm256_setr_ps(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256 dzdx = _mm256_set1_ps(t.dzdx), dzdy = _mm256_set1_ps(t.dzdy), zb = _mm256_set1_ps(t.zb);
  const __m256 zmin = _mm256_set1_ps(t.zmin), zmax = _mm256_set1_ps(t.zmax);
  for (int by = ys; by <= ye; by += 8) {
    const int rows = std::min(8, r.y1 - by);
    // Rows outside the triangle's pixel box hold no covered centre.
    const int dy_begin = std::max(0, t.y0 - by), dy_end = std::min(rows, t.y1 - by + 1);
    for (int bx = xs; bx <= xe; bx += 8) {
      std::int32_t s[3];
      int partial = 0;
      if (!classify_block(t, bx, by, s, partial)) continue;
      const int cols = std::min(8, r.x1 - bx);
      if (cols < 8) {
        depth_block_scalar(t, bx, by, cols, rows, s, partial, depth, stride, Compare, nullptr);
        continue;
      }
      const __m256 fx = _mm256_add_ps(_mm256_set1_ps(float(bx - t.x0)), lane_f);
      const __m256 zx = _mm256_add_ps(zb, _mm256_mul_ps(dzdx, fx));  // as in plane_depth()
      __m256i edge[3], step[3];
      for (int e = 0; e < 3; ++e) {
        const bool crosses = (partial & (1 << e)) != 0;
        step[e] = _mm256_set1_epi32(crosses ? t.b[e] : 0);
        edge[e] = crosses ? _mm256_add_epi32(_mm256_set1_epi32(s[e] + t.b[e] * dy_begin), a_lane[e])
                          : _mm256_setzero_si256();
      }
      for (int dy = dy_begin; dy < dy_end; ++dy) {
        const __m256i out = _mm256_or_si256(_mm256_or_si256(edge[0], edge[1]), edge[2]);
        for (int e = 0; e < 3; ++e) edge[e] = _mm256_add_epi32(edge[e], step[e]);
        const __m256 outside = _mm256_castsi256_ps(out);  // sign bit = outside
        if (_mm256_movemask_ps(outside) == 0xff) continue;
        const __m256 zy = _mm256_mul_ps(dzdy, _mm256_set1_ps(float(by + dy - t.y0)));
        __m256 z = _mm256_add_ps(zx, zy);
        z = _mm256_min_ps(zmax, _mm256_max_ps(zmin, z));
        float* p = depth + std::size_t(by + dy) * std::size_t(stride) + std::size_t(bx);
        const __m256 d = _mm256_loadu_ps(p);
        const __m256 w = _mm256_andnot_ps(outside, depth_pass(Compare, z, d));
        // blendv selects by the sign bit only; w is all-ones or all-zeros per lane.
        _mm256_storeu_ps(p, _mm256_blendv_ps(d, z, w));
      }
    }
  }
}

}  // namespace

void depth_tile_avx2(const DepthTri& t, const PixelRect& r, float* depth, int stride, DepthCompare compare,
                     std::uint32_t* counts) {
  if (counts != nullptr) {  // Coverage counting (tests) takes the scalar path.
    depth_tile_scalar(t, r, depth, stride, compare, counts);
    return;
  }
  switch (compare) {
    case DepthCompare::less:
      return depth_tile<DepthCompare::less>(t, r, depth, stride);
    case DepthCompare::less_equal:
      return depth_tile<DepthCompare::less_equal>(t, r, depth, stride);
    case DepthCompare::greater:
      return depth_tile<DepthCompare::greater>(t, r, depth, stride);
    case DepthCompare::greater_equal:
      return depth_tile<DepthCompare::greater_equal>(t, r, depth, stride);
    case DepthCompare::equal:
      return depth_tile<DepthCompare::equal>(t, r, depth, stride);
    case DepthCompare::not_equal:
      return depth_tile<DepthCompare::not_equal>(t, r, depth, stride);
    case DepthCompare::always:
      return depth_tile<DepthCompare::always>(t, r, depth, stride);
    case DepthCompare::never:
      return;
  }
}

}  // namespace cullkit::detail
