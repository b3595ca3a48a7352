// Batch classification of SoA bounds: scalar reference, SSE (baseline) and AVX2 dispatch.
// Lane result: outside = any plane has dist + r + slack < 0 (or the volume is empty/NaN);
// inside = no plane has dist - r - slack < 0; otherwise intersecting. The kernels perform the
// same float operations in the same order, so they agree bit for bit with the scalar loop.
#include <cullkit/scene/cpu_features.hpp>

#include "frustum_batch_kernels.hpp"

#include <emmintrin.h>

#include <algorithm>
#include <cmath>

namespace cullkit {
namespace {

inline Containment lane_result(bool outside, bool straddle) noexcept {
  return outside ? Containment::outside : (straddle ? Containment::intersecting : Containment::inside);
}

inline Containment scalar_box(const PlaneSet& ps, float cx, float cy, float cz, float ex, float ey,
                              float ez) noexcept {
  bool outside = !(ex >= 0.0f) || !(ey >= 0.0f) || !(ez >= 0.0f);
  bool straddle = false;
  for (int k = 0; k < ps.count; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const glm::vec4& p = ps.planes[i];
    const float dist = ((p.x * cx + p.y * cy) + p.z * cz) + p.w;
    const float r = (std::fabs(p.x) * ex + std::fabs(p.y) * ey) + std::fabs(p.z) * ez;
    outside |= ((dist + r) + ps.slack[i]) < 0.0f;
    straddle |= ((dist - r) - ps.slack[i]) < 0.0f;
  }
  return lane_result(outside, straddle);
}

inline Containment scalar_sphere(const PlaneSet& ps, float x, float y, float z, float r) noexcept {
  bool outside = !(r >= 0.0f);
  bool straddle = false;
  for (int k = 0; k < ps.count; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const glm::vec4& p = ps.planes[i];
    const float dist = ((p.x * x + p.y * y) + p.z * z) + p.w;
    outside |= ((dist + r) + ps.slack[i]) < 0.0f;
    straddle |= ((dist - r) - ps.slack[i]) < 0.0f;
  }
  return lane_result(outside, straddle);
}

inline void store4(Containment* out, __m128 outside, __m128 straddle) noexcept {
  const int o = _mm_movemask_ps(outside);
  const int s = _mm_movemask_ps(straddle);
  for (int l = 0; l < 4; ++l) out[l] = lane_result(((o >> l) & 1) != 0, ((s >> l) & 1) != 0);
}

// 4 boxes from registers; returns outside/straddle lane masks.
inline void sse_box(const PlaneSet& ps, __m128 cx, __m128 cy, __m128 cz, __m128 ex, __m128 ey, __m128 ez,
                    __m128& outside, __m128& straddle) noexcept {
  const __m128 zero = _mm_setzero_ps();
  // !(e >= 0) as a mask: cmpnge is true for NaN too.
  outside = _mm_or_ps(_mm_or_ps(_mm_cmpnge_ps(ex, zero), _mm_cmpnge_ps(ey, zero)), _mm_cmpnge_ps(ez, zero));
  straddle = zero;
  for (int k = 0; k < ps.count; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const glm::vec4& p = ps.planes[i];
    const __m128 nx = _mm_set1_ps(p.x), ny = _mm_set1_ps(p.y), nz = _mm_set1_ps(p.z), d = _mm_set1_ps(p.w);
    const __m128 ax = _mm_set1_ps(std::fabs(p.x)), ay = _mm_set1_ps(std::fabs(p.y)),
                 az = _mm_set1_ps(std::fabs(p.z));
    const __m128 slack = _mm_set1_ps(ps.slack[i]);
    const __m128 dist =
        _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(nx, cx), _mm_mul_ps(ny, cy)), _mm_mul_ps(nz, cz)), d);
    const __m128 r = _mm_add_ps(_mm_add_ps(_mm_mul_ps(ax, ex), _mm_mul_ps(ay, ey)), _mm_mul_ps(az, ez));
    outside = _mm_or_ps(outside, _mm_cmplt_ps(_mm_add_ps(_mm_add_ps(dist, r), slack), zero));
    straddle = _mm_or_ps(straddle, _mm_cmplt_ps(_mm_sub_ps(_mm_sub_ps(dist, r), slack), zero));
    if (_mm_movemask_ps(outside) == 0xf) break;  // every lane rejected: later planes change nothing
  }
}

void sse_aabbs(const PlaneSet& ps, const AabbSoaView& b, std::size_t begin, std::size_t end,
               Containment* out) noexcept {
  std::size_t i = begin;
  for (; i + 4 <= end; i += 4) {
    __m128 o, s;
    sse_box(ps, _mm_loadu_ps(&b.cx[i]), _mm_loadu_ps(&b.cy[i]), _mm_loadu_ps(&b.cz[i]),
            _mm_loadu_ps(&b.ex[i]), _mm_loadu_ps(&b.ey[i]), _mm_loadu_ps(&b.ez[i]), o, s);
    store4(out + (i - begin), o, s);
  }
  for (; i < end; ++i) out[i - begin] = scalar_box(ps, b.cx[i], b.cy[i], b.cz[i], b.ex[i], b.ey[i], b.ez[i]);
}

void sse_spheres(const PlaneSet& ps, const SphereSoaView& s, std::size_t begin, std::size_t end,
                 Containment* out) noexcept {
  const __m128 zero = _mm_setzero_ps();
  std::size_t i = begin;
  for (; i + 4 <= end; i += 4) {
    const __m128 x = _mm_loadu_ps(&s.x[i]), y = _mm_loadu_ps(&s.y[i]), z = _mm_loadu_ps(&s.z[i]);
    const __m128 r = _mm_loadu_ps(&s.radius[i]);
    __m128 outside = _mm_cmpnge_ps(r, zero);
    __m128 straddle = zero;
    for (int k = 0; k < ps.count; ++k) {
      const auto pi = static_cast<std::size_t>(k);
      const glm::vec4& p = ps.planes[pi];
      const __m128 dist =
          _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_set1_ps(p.x), x), _mm_mul_ps(_mm_set1_ps(p.y), y)),
                                _mm_mul_ps(_mm_set1_ps(p.z), z)),
                     _mm_set1_ps(p.w));
      const __m128 slack = _mm_set1_ps(ps.slack[pi]);
      outside = _mm_or_ps(outside, _mm_cmplt_ps(_mm_add_ps(_mm_add_ps(dist, r), slack), zero));
      straddle = _mm_or_ps(straddle, _mm_cmplt_ps(_mm_sub_ps(_mm_sub_ps(dist, r), slack), zero));
      if (_mm_movemask_ps(outside) == 0xf) break;
    }
    store4(out + (i - begin), outside, straddle);
  }
  for (; i < end; ++i) out[i - begin] = scalar_sphere(ps, s.x[i], s.y[i], s.z[i], s.radius[i]);
}

bool use_avx2(SimdLevel simd) noexcept {
  return (simd == SimdLevel::best || simd == SimdLevel::avx2 || simd == SimdLevel::avx512) && cpu_has_avx2();
}

}  // namespace

namespace detail {
// Scalar tails for the AVX2 file (kept here so they are compiled without -mfma).
Containment classify_box_scalar(const PlaneSet& ps, const AabbSoaView& b, std::size_t i) noexcept {
  return scalar_box(ps, b.cx[i], b.cy[i], b.cz[i], b.ex[i], b.ey[i], b.ez[i]);
}
Containment classify_sphere_scalar(const PlaneSet& ps, const SphereSoaView& s, std::size_t i) noexcept {
  return scalar_sphere(ps, s.x[i], s.y[i], s.z[i], s.radius[i]);
}
}  // namespace detail

void classify_aabbs(const PlaneSet& planes, const AabbSoaView& boxes, std::span<Containment> out,
                    SimdLevel simd) noexcept {
  const std::size_t n = std::min(boxes.size(), out.size());
  if (simd == SimdLevel::scalar) {
    for (std::size_t i = 0; i < n; ++i) out[i] = detail::classify_box_scalar(planes, boxes, i);
  } else if (use_avx2(simd)) {
    detail::classify_aabbs_avx2(planes, boxes, 0, n, out.data());
  } else {
    sse_aabbs(planes, boxes, 0, n, out.data());
  }
}

void classify_spheres(const PlaneSet& planes, const SphereSoaView& spheres, std::span<Containment> out,
                      SimdLevel simd) noexcept {
  const std::size_t n = std::min(spheres.size(), out.size());
  if (simd == SimdLevel::scalar) {
    for (std::size_t i = 0; i < n; ++i) out[i] = detail::classify_sphere_scalar(planes, spheres, i);
  } else if (use_avx2(simd)) {
    detail::classify_spheres_avx2(planes, spheres, 0, n, out.data());
  } else {
    sse_spheres(planes, spheres, 0, n, out.data());
  }
}

void classify_aabbs_indexed(const PlaneSet& planes, const AabbSoaView& boxes,
                            std::span<const std::uint32_t> ids, std::span<Containment> out,
                            SimdLevel simd) noexcept {
  const std::size_t n = std::min(ids.size(), out.size());
  const std::size_t count = boxes.size();
  if (use_avx2(simd)) {
    // The AVX2 gather kernel trusts its ids: route out-of-range ones to the scalar path.
    std::size_t i = 0;
    while (i < n) {
      std::size_t j = i;
      while (j < n && ids[j] < count) ++j;
      if (j > i) detail::classify_aabbs_indexed_avx2(planes, boxes, ids.data() + i, j - i, out.data() + i);
      if (j < n) out[j] = Containment::outside;
      i = j + 1;
    }
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    out[i] = ids[i] < count ? detail::classify_box_scalar(planes, boxes, ids[i]) : Containment::outside;
  }
}

}  // namespace cullkit
