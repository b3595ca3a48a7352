#pragma once
// Internal: the 8-lane float type V of the span kernels (occlusion_span_fill_kernel.hpp,
// masked_span_fill_kernel.hpp), each 8-lane value a pair of SSE4.1 registers (include after <smmintrin.h>, in
// a unit compiled with -msse4.1). Its operations are those the kernels list; include it inside an anonymous
// namespace, so each unit has its own copy built with its own flags.

struct M {
  __m128 lo, hi;
};

struct V {
  static constexpr int lanes = 8;  // one per triangle in the setup, one per pixel row in the spans
  using mask = M;
  __m128 lo, hi;
  static V splat(float f) noexcept { return {_mm_set1_ps(f), _mm_set1_ps(f)}; }
  static V ramp(float base) noexcept {
    const __m128 b = _mm_set1_ps(base);
    return {_mm_add_ps(b, _mm_setr_ps(0, 1, 2, 3)), _mm_add_ps(b, _mm_setr_ps(4, 5, 6, 7))};
  }
  static V gather(const float* base, int stride) noexcept {
    const auto at = [&](int l) { return base[l * stride]; };
    return {_mm_setr_ps(at(0), at(1), at(2), at(3)), _mm_setr_ps(at(4), at(5), at(6), at(7))};
  }
  static V load(const float* p) noexcept { return {_mm_loadu_ps(p), _mm_loadu_ps(p + 4)}; }
  static M first(int count) noexcept {
    const __m128i c = _mm_set1_epi32(count);
    return {_mm_castsi128_ps(_mm_cmpgt_epi32(c, _mm_setr_epi32(0, 1, 2, 3))),
            _mm_castsi128_ps(_mm_cmpgt_epi32(c, _mm_setr_epi32(4, 5, 6, 7)))};
  }
  void store(float* p) const noexcept {
    _mm_storeu_ps(p, lo);
    _mm_storeu_ps(p + 4, hi);
  }
};

#define CULLKIT_SPAN_BINARY(name, op)        \
  inline V name(V a, V b) noexcept {         \
    return {op(a.lo, b.lo), op(a.hi, b.hi)}; \
  }
#define CULLKIT_SPAN_COMPARE(name, op)       \
  inline M name(V a, V b) noexcept {         \
    return {op(a.lo, b.lo), op(a.hi, b.hi)}; \
  }
CULLKIT_SPAN_BINARY(operator+, _mm_add_ps)
CULLKIT_SPAN_BINARY(operator-, _mm_sub_ps)
CULLKIT_SPAN_BINARY(operator*, _mm_mul_ps)
CULLKIT_SPAN_BINARY(operator/, _mm_div_ps)
CULLKIT_SPAN_BINARY(min, _mm_min_ps)
CULLKIT_SPAN_BINARY(max, _mm_max_ps)
CULLKIT_SPAN_COMPARE(ge, _mm_cmpge_ps)
CULLKIT_SPAN_COMPARE(gt, _mm_cmpgt_ps)
CULLKIT_SPAN_COMPARE(le, _mm_cmple_ps)
CULLKIT_SPAN_COMPARE(lt, _mm_cmplt_ps)
#undef CULLKIT_SPAN_BINARY
#undef CULLKIT_SPAN_COMPARE

inline V abs(V a) noexcept {
  const __m128 sign = _mm_set1_ps(-0.0f);
  return {_mm_andnot_ps(sign, a.lo), _mm_andnot_ps(sign, a.hi)};
}
inline V ceil(V a) noexcept {
  return {_mm_round_ps(a.lo, _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC),
          _mm_round_ps(a.hi, _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC)};
}
inline V floor(V a) noexcept {
  return {_mm_round_ps(a.lo, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC),
          _mm_round_ps(a.hi, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC)};
}
inline M mand(M a, M b) noexcept {
  return {_mm_and_ps(a.lo, b.lo), _mm_and_ps(a.hi, b.hi)};
}
inline M mor(M a, M b) noexcept {
  return {_mm_or_ps(a.lo, b.lo), _mm_or_ps(a.hi, b.hi)};
}
inline std::uint32_t bits(M m) noexcept {
  return static_cast<std::uint32_t>(_mm_movemask_ps(m.lo) | (_mm_movemask_ps(m.hi) << 4));
}
inline V select(M m, V a, V b) noexcept {
  return {_mm_blendv_ps(b.lo, a.lo, m.lo), _mm_blendv_ps(b.hi, a.hi, m.hi)};
}
inline float reduce_min(V a) noexcept {
  __m128 m = _mm_min_ps(a.lo, a.hi);
  m = _mm_min_ps(m, _mm_movehl_ps(m, m));
  return _mm_cvtss_f32(_mm_min_ss(m, _mm_shuffle_ps(m, m, 1)));
}
inline float reduce_max(V a) noexcept {
  __m128 m = _mm_max_ps(a.lo, a.hi);
  m = _mm_max_ps(m, _mm_movehl_ps(m, m));
  return _mm_cvtss_f32(_mm_max_ss(m, _mm_shuffle_ps(m, m, 1)));
}
