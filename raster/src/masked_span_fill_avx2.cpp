// AVX2 build (compiled with -mavx2, dispatched at run time) of the masked span fill (masked_span_fill.hpp;
// body in masked_span_fill_kernel.hpp).
#include "masked_span_fill.hpp"

#include <immintrin.h>

#include <algorithm>
#include <cstddef>

namespace cullkit::detail {
namespace {

#include "masked_rows_avx2.hpp"
#include "occlusion_lanes_avx2.hpp"

// Lane r's span from two per-lane shifts: bits s..e-1 with s = clamp(start - x_lo, 0, 2^24), e = clamp(end -
// x_lo + 1, 0, 2^24): ones shifted left by s, less ones shifted left by e (VPSLLVD gives 0 for counts of 32
// and more).
inline B span_bits(V start, V end, int x_lo) noexcept {
  const __m256 base = _mm256_set1_ps(static_cast<float>(x_lo));
  const __m256 zero = _mm256_setzero_ps();
  const __m256i s = _mm256_cvtps_epi32(_mm256_max_ps(_mm256_sub_ps(start.v, base), zero));
  const __m256i e = _mm256_cvtps_epi32(
      _mm256_max_ps(_mm256_add_ps(_mm256_sub_ps(end.v, base), _mm256_set1_ps(1.0f)), zero));
  const __m256i ones = _mm256_set1_epi32(-1);
  return {_mm256_andnot_si256(_mm256_sllv_epi32(ones, e), _mm256_sllv_epi32(ones, s))};
}

#include "masked_span_fill_kernel.hpp"

}  // namespace

MaskedSpanFillResult masked_span_fill_avx2(const glm::vec4* v, int count, const MaskedTiles& tiles) noexcept {
  return masked_span_fill<V>(v, count, tiles);
}

}  // namespace cullkit::detail
