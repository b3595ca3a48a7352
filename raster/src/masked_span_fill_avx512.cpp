// AVX-512 build (compiled with -mavx512f, dispatched at run time) of the masked span fill
// (masked_span_fill.hpp; body in masked_span_fill_kernel.hpp). The setup is the AVX2 build's
// (eight triangles per batch); the spans are solved for sixteen pixel rows, two tile rows, per
// 16-lane vector, and their coverage bits built for both tile rows at once. The same IEEE
// operations per row as every other build, so the same bits.
#include "masked_span_fill.hpp"

// GCC 12's AVX-512 intrinsics build their pass-through operands with _mm512_undefined_ps(),
// which self-initialises (__m512 __Y = __Y) and trips -Wuninitialized where they are inlined.
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>

#include <algorithm>
#include <cstddef>

namespace cullkit::detail {
namespace {

#include "masked_rows_avx2.hpp"
#include "occlusion_lanes_avx2.hpp"

// Sixteen pixel rows (two tile rows) per value: the row type of span_rows().
struct V16 {
  static constexpr int lanes = 16;
  using mask = __mmask16;
  __m512 v;
  static V16 splat(float f) noexcept { return {_mm512_set1_ps(f)}; }
  static V16 ramp(float base) noexcept {
    return {_mm512_add_ps(_mm512_set1_ps(base),
                          _mm512_setr_ps(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15))};
  }
};
inline V16 operator+(V16 a, V16 b) noexcept {
  return {_mm512_add_ps(a.v, b.v)};
}
inline V16 operator-(V16 a, V16 b) noexcept {
  return {_mm512_sub_ps(a.v, b.v)};
}
inline V16 operator*(V16 a, V16 b) noexcept {
  return {_mm512_mul_ps(a.v, b.v)};
}
// Operand order as _mm256_min_ps / _mm256_max_ps (the same result for the non-NaN values here).
inline V16 min(V16 a, V16 b) noexcept {
  return {_mm512_min_ps(a.v, b.v)};
}
inline V16 max(V16 a, V16 b) noexcept {
  return {_mm512_max_ps(a.v, b.v)};
}
inline V16 ceil(V16 a) noexcept {
  return {_mm512_roundscale_ps(a.v, _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC)};
}
inline V16 floor(V16 a) noexcept {
  return {_mm512_roundscale_ps(a.v, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC)};
}
inline __mmask16 ge(V16 a, V16 b) noexcept {
  return _mm512_cmp_ps_mask(a.v, b.v, _CMP_GE_OQ);
}
inline __mmask16 le(V16 a, V16 b) noexcept {
  return _mm512_cmp_ps_mask(a.v, b.v, _CMP_LE_OQ);
}
inline __mmask16 mand(__mmask16 a, __mmask16 b) noexcept {
  return static_cast<__mmask16>(a & b);
}
inline std::uint32_t bits(__mmask16 m) noexcept {
  return static_cast<std::uint32_t>(m);
}
// a where m is set, else b (as _mm256_blendv_ps(b, a, m)).
inline V16 select(__mmask16 m, V16 a, V16 b) noexcept {
  return {_mm512_mask_blend_ps(m, b.v, a.v)};
}

// The rows of two vertically adjacent tiles: lanes 0..7 the upper tile's, 8..15 the lower's.
struct B16 {
  __m512i v;
};
// Bits s..e-1 per row with s = clamp(start - x_lo, 0, 2^24), e = clamp(end - x_lo + 1, 0, 2^24):
// ones shifted left by s, less ones shifted left by e (VPSLLVD gives 0 for counts of 32 and
// more), as the AVX2 build's span_bits().
inline B16 span_bits(V16 start, V16 end, int x_lo) noexcept {
  const __m512 base = _mm512_set1_ps(static_cast<float>(x_lo));
  const __m512 zero = _mm512_setzero_ps();
  const __m512i s = _mm512_cvtps_epi32(_mm512_max_ps(_mm512_sub_ps(start.v, base), zero));
  const __m512i e = _mm512_cvtps_epi32(
      _mm512_max_ps(_mm512_add_ps(_mm512_sub_ps(end.v, base), _mm512_set1_ps(1.0f)), zero));
  const __m512i ones = _mm512_set1_epi32(-1);
  return {_mm512_andnot_si512(_mm512_sllv_epi32(ones, e), _mm512_sllv_epi32(ones, s))};
}
// Tile row h (0 upper, 1 lower) of the two.
inline B tile_cover(B16 cover, int h) noexcept {
  return {h == 0 ? _mm512_castsi512_si256(cover.v) : _mm512_extracti64x4_epi64(cover.v, 1)};
}

#include "masked_span_fill_kernel.hpp"

}  // namespace

MaskedSpanFillResult masked_span_fill_avx512(const glm::vec4* v, int count,
                                             const MaskedTiles& tiles) noexcept {
  return masked_span_fill<V, V16>(v, count, tiles);
}

}  // namespace cullkit::detail
