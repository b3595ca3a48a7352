// AVX2 (8-lane) batch classification. Compiled with -mavx2 (cullkit_enable_avx2); callers
// dispatch with cpu_has_avx2(). Explicit mul/add intrinsics (no FMA) keep results identical to
// the scalar reference.
#include "frustum_batch_kernels.hpp"

#include <immintrin.h>

#include <cmath>

namespace cullkit::detail {

namespace {

inline void store8(Containment* out, __m256 outside, __m256 straddle) noexcept {
  const int o = _mm256_movemask_ps(outside);
  const int s = _mm256_movemask_ps(straddle);
  for (int l = 0; l < 8; ++l) {
    const bool lo = ((o >> l) & 1) != 0, ls = ((s >> l) & 1) != 0;
    out[l] = lo ? Containment::outside : (ls ? Containment::intersecting : Containment::inside);
  }
}

inline void box8(const PlaneSet& ps, __m256 cx, __m256 cy, __m256 cz, __m256 ex, __m256 ey, __m256 ez,
                 Containment* out) noexcept {
  const __m256 zero = _mm256_setzero_ps();
  __m256 outside =
      _mm256_or_ps(_mm256_or_ps(_mm256_cmp_ps(ex, zero, _CMP_NGE_UQ), _mm256_cmp_ps(ey, zero, _CMP_NGE_UQ)),
                   _mm256_cmp_ps(ez, zero, _CMP_NGE_UQ));
  __m256 straddle = zero;
  for (int k = 0; k < ps.count; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const glm::vec4& p = ps.planes[i];
    const __m256 dist = _mm256_add_ps(_mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(p.x), cx),
                                                                  _mm256_mul_ps(_mm256_set1_ps(p.y), cy)),
                                                    _mm256_mul_ps(_mm256_set1_ps(p.z), cz)),
                                      _mm256_set1_ps(p.w));
    const __m256 r = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(std::fabs(p.x)), ex),
                                                 _mm256_mul_ps(_mm256_set1_ps(std::fabs(p.y)), ey)),
                                   _mm256_mul_ps(_mm256_set1_ps(std::fabs(p.z)), ez));
    const __m256 slack = _mm256_set1_ps(ps.slack[i]);
    outside =
        _mm256_or_ps(outside, _mm256_cmp_ps(_mm256_add_ps(_mm256_add_ps(dist, r), slack), zero, _CMP_LT_OQ));
    straddle =
        _mm256_or_ps(straddle, _mm256_cmp_ps(_mm256_sub_ps(_mm256_sub_ps(dist, r), slack), zero, _CMP_LT_OQ));
    if (_mm256_movemask_ps(outside) == 0xff) break;
  }
  store8(out, outside, straddle);
}

}  // namespace

void classify_aabbs_avx2(const PlaneSet& ps, const AabbSoaView& b, std::size_t begin, std::size_t end,
                         Containment* out) noexcept {
  std::size_t i = begin;
  for (; i + 8 <= end; i += 8) {
    box8(ps, _mm256_loadu_ps(&b.cx[i]), _mm256_loadu_ps(&b.cy[i]), _mm256_loadu_ps(&b.cz[i]),
         _mm256_loadu_ps(&b.ex[i]), _mm256_loadu_ps(&b.ey[i]), _mm256_loadu_ps(&b.ez[i]), out + (i - begin));
  }
  for (; i < end; ++i) out[i - begin] = classify_box_scalar(ps, b, i);
}

void classify_aabbs_indexed_avx2(const PlaneSet& ps, const AabbSoaView& b, const std::uint32_t* ids,
                                 std::size_t n, Containment* out) noexcept {
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m256i idx = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ids + i));
    box8(ps, _mm256_i32gather_ps(b.cx.data(), idx, 4), _mm256_i32gather_ps(b.cy.data(), idx, 4),
         _mm256_i32gather_ps(b.cz.data(), idx, 4), _mm256_i32gather_ps(b.ex.data(), idx, 4),
         _mm256_i32gather_ps(b.ey.data(), idx, 4), _mm256_i32gather_ps(b.ez.data(), idx, 4), out + i);
  }
  for (; i < n; ++i) out[i] = classify_box_scalar(ps, b, ids[i]);
}

void classify_spheres_avx2(const PlaneSet& ps, const SphereSoaView& s, std::size_t begin, std::size_t end,
                           Containment* out) noexcept {
  const __m256 zero = _mm256_setzero_ps();
  std::size_t i = begin;
  for (; i + 8 <= end; i += 8) {
    const __m256 x = _mm256_loadu_ps(&s.x[i]), y = _mm256_loadu_ps(&s.y[i]), z = _mm256_loadu_ps(&s.z[i]);
    const __m256 r = _mm256_loadu_ps(&s.radius[i]);
    __m256 outside = _mm256_cmp_ps(r, zero, _CMP_NGE_UQ);
    __m256 straddle = zero;
    for (int k = 0; k < ps.count; ++k) {
      const auto pi = static_cast<std::size_t>(k);
      const glm::vec4& p = ps.planes[pi];
      const __m256 dist = _mm256_add_ps(_mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(p.x), x),
                                                                    _mm256_mul_ps(_mm256_set1_ps(p.y), y)),
                                                      _mm256_mul_ps(_mm256_set1_ps(p.z), z)),
                                        _mm256_set1_ps(p.w));
      const __m256 slack = _mm256_set1_ps(ps.slack[pi]);
      outside = _mm256_or_ps(outside,
                             _mm256_cmp_ps(_mm256_add_ps(_mm256_add_ps(dist, r), slack), zero, _CMP_LT_OQ));
      straddle = _mm256_or_ps(straddle,
                              _mm256_cmp_ps(_mm256_sub_ps(_mm256_sub_ps(dist, r), slack), zero, _CMP_LT_OQ));
      if (_mm256_movemask_ps(outside) == 0xff) break;
    }
    store8(out + (i - begin), outside, straddle);
  }
  for (; i < end; ++i) out[i - begin] = classify_sphere_scalar(ps, s, i);
}

}  // namespace cullkit::detail
