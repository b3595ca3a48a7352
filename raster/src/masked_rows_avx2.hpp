#pragma once
// Internal: the mask-row type B of the masked span fill (masked_span_fill_kernel.hpp) as one
// 8 x 32-bit AVX2 register, with the operations masked_update_tile() takes (masked_tile.hpp).
// Shared by the AVX2 and AVX-512 builds; include it after <immintrin.h> inside an anonymous
// namespace, so each unit has its own copy built with its own flags.

// The 8 mask rows of a tile.
struct B {
  __m256i v;
  static B load(const std::uint32_t* p) noexcept {
    return {_mm256_loadu_si256(reinterpret_cast<const __m256i*>(p))};
  }
  void store(std::uint32_t* p) const noexcept { _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), v); }
};
inline B operator|(B a, B b) noexcept {
  return {_mm256_or_si256(a.v, b.v)};
}
inline bool none(B a) noexcept {
  return _mm256_testz_si256(a.v, a.v) != 0;
}
inline B clear_if(B a, bool c) noexcept {
  return {_mm256_andnot_si256(_mm256_set1_epi32(-static_cast<int>(c)), a.v)};
}
inline bool all_set(B a) noexcept {
  return _mm256_testc_si256(a.v, _mm256_set1_epi32(-1)) != 0;
}
