// SSE4.1 build (compiled with -msse4.1, dispatched at run time) of the masked span fill
// (masked_span_fill.hpp; body in masked_span_fill_kernel.hpp).
#include "masked_span_fill.hpp"

#include <smmintrin.h>

#include <algorithm>
#include <cstddef>

namespace cullkit::detail {
namespace {

#include "occlusion_lanes_sse41.hpp"

// The mask rows: two 4 x 32-bit registers; spans built per lane (SSE4.1 has no per-lane shifts).
struct B {
  __m128i lo, hi;
  static B load(const std::uint32_t* p) noexcept {
    return {_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)),
            _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 4))};
  }
  void store(std::uint32_t* p) const noexcept {
    _mm_storeu_si128(reinterpret_cast<__m128i*>(p), lo);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(p + 4), hi);
  }
};
inline B operator|(B a, B b) noexcept {
  return {_mm_or_si128(a.lo, b.lo), _mm_or_si128(a.hi, b.hi)};
}
inline bool none(B a) noexcept {
  const __m128i any = _mm_or_si128(a.lo, a.hi);
  return _mm_testz_si128(any, any) != 0;
}
inline B clear_if(B a, bool c) noexcept {
  const __m128i keep = _mm_set1_epi32(-static_cast<int>(c));
  return {_mm_andnot_si128(keep, a.lo), _mm_andnot_si128(keep, a.hi)};
}
inline bool all_set(B a) noexcept {
  return _mm_test_all_ones(_mm_and_si128(a.lo, a.hi)) != 0;
}
inline B span_bits(V start, V end, int x_lo) noexcept {
  alignas(16) float s[8], e[8];
  start.store(s), end.store(e);
  alignas(16) std::uint32_t rows[8];
  for (int r = 0; r < 8; ++r)
    rows[r] = masked_span_bits(static_cast<int>(s[r]), static_cast<int>(e[r]), x_lo);
  return B::load(rows);
}

#include "masked_span_fill_kernel.hpp"

}  // namespace

MaskedSpanFillResult masked_span_fill_sse41(const glm::vec4* v, int count,
                                            const MaskedTiles& tiles) noexcept {
  return masked_span_fill<V>(v, count, tiles);
}

}  // namespace cullkit::detail
