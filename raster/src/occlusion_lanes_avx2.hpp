#pragma once
// Internal: the 8-lane float type V of the span kernels (occlusion_span_fill_kernel.hpp,
// masked_span_fill_kernel.hpp), one AVX2 register per 8-lane value (include after <immintrin.h>, in a unit
// compiled with -mavx2). Its operations are those the kernels list; include it inside an anonymous namespace,
// so each unit has its own copy built with its own flags.

struct V {
  static constexpr int lanes = 8;  // one per triangle in the setup, one per pixel row in the spans
  using mask = __m256;
  __m256 v;
  static V splat(float f) noexcept { return {_mm256_set1_ps(f)}; }
  static V ramp(float base) noexcept {
    return {_mm256_add_ps(_mm256_set1_ps(base), _mm256_setr_ps(0, 1, 2, 3, 4, 5, 6, 7))};
  }
  static V gather(const float* base, int stride) noexcept {
    const __m256i index =
        _mm256_mullo_epi32(_mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7), _mm256_set1_epi32(stride));
    return {_mm256_i32gather_ps(base, index, 4)};
  }
  static V load(const float* p) noexcept { return {_mm256_loadu_ps(p)}; }
  static mask first(int count) noexcept {
    return _mm256_castsi256_ps(
        _mm256_cmpgt_epi32(_mm256_set1_epi32(count), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7)));
  }
  void store(float* p) const noexcept { _mm256_storeu_ps(p, v); }
};

inline V operator+(V a, V b) noexcept {
  return {_mm256_add_ps(a.v, b.v)};
}
inline V operator-(V a, V b) noexcept {
  return {_mm256_sub_ps(a.v, b.v)};
}
inline V operator*(V a, V b) noexcept {
  return {_mm256_mul_ps(a.v, b.v)};
}
inline V operator/(V a, V b) noexcept {
  return {_mm256_div_ps(a.v, b.v)};
}
inline V min(V a, V b) noexcept {
  return {_mm256_min_ps(a.v, b.v)};
}
inline V max(V a, V b) noexcept {
  return {_mm256_max_ps(a.v, b.v)};
}
inline V abs(V a) noexcept {
  return {_mm256_andnot_ps(_mm256_set1_ps(-0.0f), a.v)};
}
inline V ceil(V a) noexcept {
  return {_mm256_round_ps(a.v, _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC)};
}
inline V floor(V a) noexcept {
  return {_mm256_round_ps(a.v, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC)};
}
inline __m256 ge(V a, V b) noexcept {
  return _mm256_cmp_ps(a.v, b.v, _CMP_GE_OQ);
}
inline __m256 gt(V a, V b) noexcept {
  return _mm256_cmp_ps(a.v, b.v, _CMP_GT_OQ);
}
inline __m256 le(V a, V b) noexcept {
  return _mm256_cmp_ps(a.v, b.v, _CMP_LE_OQ);
}
inline __m256 lt(V a, V b) noexcept {
  return _mm256_cmp_ps(a.v, b.v, _CMP_LT_OQ);
}
inline __m256 mand(__m256 a, __m256 b) noexcept {
  return _mm256_and_ps(a, b);
}
inline __m256 mor(__m256 a, __m256 b) noexcept {
  return _mm256_or_ps(a, b);
}
inline std::uint32_t bits(__m256 m) noexcept {
  return static_cast<std::uint32_t>(_mm256_movemask_ps(m));
}
inline V select(__m256 m, V a, V b) noexcept {
  return {_mm256_blendv_ps(b.v, a.v, m)};
}
// Horizontal reductions in the scalar reference's order need not match it: min and max of
// non-NaN values are exact whatever the order.
inline float reduce_min(V a) noexcept {
  __m128 m = _mm_min_ps(_mm256_castps256_ps128(a.v), _mm256_extractf128_ps(a.v, 1));
  m = _mm_min_ps(m, _mm_movehl_ps(m, m));
  return _mm_cvtss_f32(_mm_min_ss(m, _mm_shuffle_ps(m, m, 1)));
}
inline float reduce_max(V a) noexcept {
  __m128 m = _mm_max_ps(_mm256_castps256_ps128(a.v), _mm256_extractf128_ps(a.v, 1));
  m = _mm_max_ps(m, _mm_movehl_ps(m, m));
  return _mm_cvtss_f32(_mm_max_ss(m, _mm_shuffle_ps(m, m, 1)));
}
