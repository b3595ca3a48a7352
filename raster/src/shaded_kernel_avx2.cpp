// AVX2 kernels of the shaded renderer (shaded_raster.hpp): 4-sample coverage and depth of one
// pixel per register (exact 64-bit edge functions stepped by addition, the reference's double
// depth arithmetic in the same order: bit-identical coverage and depth), and Blinn-Phong / Phong
// lighting of 8 pixels per register. Compiled with -mavx2, dispatched at run time.
#include "raster_front_end.hpp"
#include "shaded_raster.hpp"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace cullkit::detail {
namespace {

inline __m128 depth_pass(DepthCompare c, __m128 z, __m128 d) {
  switch (c) {
    case DepthCompare::less:
      return _mm_cmp_ps(z, d, _CMP_LT_OQ);
    case DepthCompare::less_equal:
      return _mm_cmp_ps(z, d, _CMP_LE_OQ);
    case DepthCompare::greater:
      return _mm_cmp_ps(z, d, _CMP_GT_OQ);
    case DepthCompare::greater_equal:
      return _mm_cmp_ps(z, d, _CMP_GE_OQ);
    case DepthCompare::equal:
      return _mm_cmp_ps(z, d, _CMP_EQ_OQ);
    case DepthCompare::not_equal:
      return _mm_cmp_ps(z, d, _CMP_NEQ_UQ);
    case DepthCompare::always:
      return _mm_castsi128_ps(_mm_set1_epi32(-1));
    case DepthCompare::never:
      return _mm_setzero_ps();
  }
  return _mm_setzero_ps();
}

// Exact int64 -> double for |v| < 2^51 (edge values inside a guard-band triangle are < 2^50):
// add the bits of 1.5 * 2^52, reinterpret, subtract 1.5 * 2^52.
inline __m256d to_double(__m256i v) {
  const __m256i magic_i = _mm256_castpd_si256(_mm256_set1_pd(6755399441055744.0));
  return _mm256_sub_pd(_mm256_castsi256_pd(_mm256_add_epi64(v, magic_i)), _mm256_set1_pd(6755399441055744.0));
}

template <DepthCompare C>
int cover4(const ShadedTri& t, const TileView& tile, bool depth_write,
           const std::array<std::array<int, 2>, 4>& offs, ShadeRequest* out) noexcept {
  const int xs = std::max(tile.x0, t.x0), xe = std::min(tile.x1 - 1, t.x1);
  const int ys = std::max(tile.y0, t.y0), ye = std::min(tile.y1 - 1, t.y1);
  if (xs > xe || ys > ye) return 0;
  alignas(32) std::int64_t init[3][4];
  for (int k = 0; k < 3; ++k) {
    for (int s = 0; s < 4; ++s) {
      const std::int64_t X = std::int64_t(xs) * 256 + offs[s][0], Y = std::int64_t(ys) * 256 + offs[s][1];
      init[k][s] = t.a[k] * X + t.b[k] * Y + t.c[k];
    }
  }
  __m256i row0 = _mm256_load_si256(reinterpret_cast<const __m256i*>(init[0]));
  __m256i row1 = _mm256_load_si256(reinterpret_cast<const __m256i*>(init[1]));
  __m256i row2 = _mm256_load_si256(reinterpret_cast<const __m256i*>(init[2]));
  const __m256i sx0 = _mm256_set1_epi64x(256 * t.a[0]), sx1 = _mm256_set1_epi64x(256 * t.a[1]),
                sx2 = _mm256_set1_epi64x(256 * t.a[2]);
  const __m256i sy0 = _mm256_set1_epi64x(256 * t.b[0]), sy1 = _mm256_set1_epi64x(256 * t.b[1]),
                sy2 = _mm256_set1_epi64x(256 * t.b[2]);
  const __m256i bias1 = _mm256_set1_epi64x(t.bias[1]), bias2 = _mm256_set1_epi64x(t.bias[2]);
  const __m256d inv = _mm256_set1_pd(t.inv_area2), one = _mm256_set1_pd(1.0);
  const __m256d z0 = _mm256_set1_pd(double(t.z[0])), z1 = _mm256_set1_pd(double(t.z[1])),
                z2 = _mm256_set1_pd(double(t.z[2]));
  const __m128 zlo = _mm_set1_ps(std::min({t.z[0], t.z[1], t.z[2]}));
  const __m128 zhi = _mm_set1_ps(std::max({t.z[0], t.z[1], t.z[2]}));
  int n = 0;
  for (int py = ys; py <= ye; ++py) {
    __m256i e0 = row0, e1 = row1, e2 = row2;
    std::uint32_t sample = std::uint32_t(((py - tile.y0) * tile_size + (xs - tile.x0)) * 4);
    for (int px = xs; px <= xe; ++px, sample += 4) {
      const int outside =
          _mm256_movemask_pd(_mm256_castsi256_pd(_mm256_or_si256(e0, _mm256_or_si256(e1, e2))));
      if (outside != 0xF) {
        const __m256d l0 = _mm256_mul_pd(to_double(_mm256_add_epi64(e1, bias1)), inv);
        const __m256d l1 = _mm256_mul_pd(to_double(_mm256_add_epi64(e2, bias2)), inv);
        const __m256d l2 = _mm256_sub_pd(_mm256_sub_pd(one, l0), l1);
        const __m256d zd =
            _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(l0, z0), _mm256_mul_pd(l1, z1)), _mm256_mul_pd(l2, z2));
        const __m128 z = _mm_min_ps(zhi, _mm_max_ps(zlo, _mm256_cvtpd_ps(zd)));
        const __m128 pass = depth_pass(C, z, _mm_loadu_ps(tile.depth + sample));
        const int mask = ~outside & _mm_movemask_ps(pass) & 0xF;
        if (mask != 0) {
          alignas(32) double a0[4], a1[4];
          _mm256_store_pd(a0, l0);
          _mm256_store_pd(a1, l1);
          const int first = __builtin_ctz(unsigned(mask));
          out[n++] = {a0[first], a1[first], &t, sample, std::uint32_t(mask)};
          if (depth_write) {
            const __m128i m = _mm_cmpgt_epi32(_mm_and_si128(_mm_set1_epi32(mask), _mm_setr_epi32(1, 2, 4, 8)),
                                              _mm_setzero_si128());
            _mm_maskstore_ps(tile.depth + sample, m, z);
          }
        }
      }
      e0 = _mm256_add_epi64(e0, sx0);
      e1 = _mm256_add_epi64(e1, sx1);
      e2 = _mm256_add_epi64(e2, sx2);
    }
    row0 = _mm256_add_epi64(row0, sy0);
    row1 = _mm256_add_epi64(row1, sy1);
    row2 = _mm256_add_epi64(row2, sy2);
  }
  return n;
}

// ---- lighting, 8 lanes ----

struct V3 {
  __m256 x, y, z;
};
inline V3 sub(const V3& a, const V3& b) {
  return {_mm256_sub_ps(a.x, b.x), _mm256_sub_ps(a.y, b.y), _mm256_sub_ps(a.z, b.z)};
}
inline __m256 dot(const V3& a, const V3& b) {
  return _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(a.x, b.x), _mm256_mul_ps(a.y, b.y)),
                       _mm256_mul_ps(a.z, b.z));
}
inline V3 scale(const V3& a, __m256 s) {
  return {_mm256_mul_ps(a.x, s), _mm256_mul_ps(a.y, s), _mm256_mul_ps(a.z, s)};
}
inline V3 select(__m256 m, const V3& a, const V3& b) {  // m ? a : b
  return {_mm256_blendv_ps(b.x, a.x, m), _mm256_blendv_ps(b.y, a.y, m), _mm256_blendv_ps(b.z, a.z, m)};
}
inline V3 splat(const float* v) {
  return {_mm256_set1_ps(v[0]), _mm256_set1_ps(v[1]), _mm256_set1_ps(v[2])};
}

// log2 for x > 0 (normal floats): x = m 2^e with m in [sqrt(1/2), sqrt(2)), t = (m - 1) / (m + 1),
// log2 m = 2 / ln 2 (t + t^3 / 3 + ... + t^9 / 9) (|t| <= 0.172: truncation below 1e-9).
inline __m256 log2_ps(__m256 x) {
  const __m256i bits = _mm256_castps_si256(x);
  __m256 e = _mm256_cvtepi32_ps(_mm256_sub_epi32(_mm256_srli_epi32(bits, 23), _mm256_set1_epi32(127)));
  __m256 m = _mm256_castsi256_ps(
      _mm256_or_si256(_mm256_and_si256(bits, _mm256_set1_epi32(0x7fffff)), _mm256_set1_epi32(0x3f800000)));
  const __m256 big = _mm256_cmp_ps(m, _mm256_set1_ps(1.41421356f), _CMP_GT_OQ);
  m = _mm256_blendv_ps(m, _mm256_mul_ps(m, _mm256_set1_ps(0.5f)), big);
  e = _mm256_add_ps(e, _mm256_and_ps(big, _mm256_set1_ps(1.0f)));
  const __m256 t =
      _mm256_div_ps(_mm256_sub_ps(m, _mm256_set1_ps(1.0f)), _mm256_add_ps(m, _mm256_set1_ps(1.0f)));
  const __m256 t2 = _mm256_mul_ps(t, t);
  constexpr float k = 2.0f / 0.69314718f;
  __m256 p = _mm256_set1_ps(k / 9.0f);
  p = _mm256_add_ps(_mm256_mul_ps(p, t2), _mm256_set1_ps(k / 7.0f));
  p = _mm256_add_ps(_mm256_mul_ps(p, t2), _mm256_set1_ps(k / 5.0f));
  p = _mm256_add_ps(_mm256_mul_ps(p, t2), _mm256_set1_ps(k / 3.0f));
  p = _mm256_add_ps(_mm256_mul_ps(p, t2), _mm256_set1_ps(k));
  return _mm256_add_ps(e, _mm256_mul_ps(p, t));
}

// 2^y: y = n + f with |f| <= 1/2, 2^f = exp(f ln 2) by its Taylor series to degree 7 (error
// below 1e-8), 2^n added to the exponent bits; y < -126 gives 0.
inline __m256 exp2_ps(__m256 y) {
  const __m256 lo = _mm256_cmp_ps(y, _mm256_set1_ps(-126.0f), _CMP_LT_OQ);
  y = _mm256_min_ps(_mm256_max_ps(y, _mm256_set1_ps(-126.0f)), _mm256_set1_ps(127.0f));
  const __m256 n = _mm256_round_ps(y, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  const __m256 u = _mm256_mul_ps(_mm256_sub_ps(y, n), _mm256_set1_ps(0.69314718f));
  __m256 p = _mm256_add_ps(_mm256_set1_ps(1.0f), _mm256_mul_ps(u, _mm256_set1_ps(1.0f / 7.0f)));
  for (float d : {6.0f, 5.0f, 4.0f, 3.0f, 2.0f, 1.0f})
    p = _mm256_add_ps(_mm256_set1_ps(1.0f), _mm256_mul_ps(_mm256_mul_ps(u, _mm256_set1_ps(1.0f / d)), p));
  const __m256i scaled =
      _mm256_add_epi32(_mm256_castps_si256(p), _mm256_slli_epi32(_mm256_cvtps_epi32(n), 23));
  return _mm256_andnot_ps(lo, _mm256_castsi256_ps(scaled));
}

// x^y for x >= 0, y > 0 (0 for x below the smallest normal float).
inline __m256 pow_ps(__m256 x, __m256 y) {
  const __m256 tiny = _mm256_cmp_ps(x, _mm256_set1_ps(1.17549435e-38f), _CMP_LT_OQ);
  const __m256 r = exp2_ps(_mm256_mul_ps(y, log2_ps(_mm256_max_ps(x, _mm256_set1_ps(1.17549435e-38f)))));
  return _mm256_andnot_ps(tiny, r);
}

// to_rgba8's rounding: NaN and <= 0 -> 0, >= 1 -> 255, else trunc(v * 255 + 0.5).
inline __m256i quantize(__m256 v) {
  v = _mm256_min_ps(_mm256_max_ps(v, _mm256_setzero_ps()), _mm256_set1_ps(1.0f));
  return _mm256_cvttps_epi32(_mm256_add_ps(_mm256_mul_ps(v, _mm256_set1_ps(255.0f)), _mm256_set1_ps(0.5f)));
}

}  // namespace

int cover4_avx2(const ShadedTri& t, const TileView& tile, DepthCompare compare, bool depth_write,
                const std::array<std::array<int, 2>, 4>& offs, ShadeRequest* out) noexcept {
  switch (compare) {
    case DepthCompare::less:
      return cover4<DepthCompare::less>(t, tile, depth_write, offs, out);
    case DepthCompare::less_equal:
      return cover4<DepthCompare::less_equal>(t, tile, depth_write, offs, out);
    case DepthCompare::greater:
      return cover4<DepthCompare::greater>(t, tile, depth_write, offs, out);
    case DepthCompare::greater_equal:
      return cover4<DepthCompare::greater_equal>(t, tile, depth_write, offs, out);
    case DepthCompare::equal:
      return cover4<DepthCompare::equal>(t, tile, depth_write, offs, out);
    case DepthCompare::not_equal:
      return cover4<DepthCompare::not_equal>(t, tile, depth_write, offs, out);
    case DepthCompare::always:
      return cover4<DepthCompare::always>(t, tile, depth_write, offs, out);
    case DepthCompare::never:
      return 0;
  }
  return 0;
}

void shade8_avx2(const PhongFrame& f, const ShadeRequest* req, const PhongMaterial* const* mats, int n,
                 std::uint8_t* color) noexcept {
  // Perspective-correct attributes per lane in double, exactly as the scalar reference does.
  alignas(32) float px[8] = {}, py[8] = {}, pz[8] = {}, nx[8] = {}, ny[8] = {}, nz[8] = {};
  alignas(32) float ka[3][8] = {}, kd[3][8] = {}, ks[3][8] = {}, sh[8];
  for (int i = 0; i < 8; ++i) sh[i] = 1.0f;
  for (int i = 0; i < n; ++i) {
    const ShadedTri& t = *req[i].tri;
    const double l0 = req[i].l0, l1 = req[i].l1, l2 = 1.0 - l0 - l1;
    const double iw = l0 * t.inv_w[0] + l1 * t.inv_w[1] + l2 * t.inv_w[2];
    float a[6];
    for (int k = 0; k < 6; ++k)
      a[k] = float((l0 * t.attr_w[0][k] + l1 * t.attr_w[1][k] + l2 * t.attr_w[2][k]) / iw);
    px[i] = a[0], py[i] = a[1], pz[i] = a[2], nx[i] = a[3], ny[i] = a[4], nz[i] = a[5];
    const PhongMaterial& m = *mats[i];
    for (int c = 0; c < 3; ++c) ka[c][i] = m.ka[c], kd[c][i] = m.kd[c], ks[c][i] = m.ks[c];
    sh[i] = m.shininess;
  }
  const __m256 zero = _mm256_setzero_ps(), onef = _mm256_set1_ps(1.0f);
  const V3 p{_mm256_load_ps(px), _mm256_load_ps(py), _mm256_load_ps(pz)};
  V3 nrm{_mm256_load_ps(nx), _mm256_load_ps(ny), _mm256_load_ps(nz)};
  const V3 eye = splat(f.eye);
  const V3 to_eye = sub(eye, p);
  const __m256 eye_len = _mm256_sqrt_ps(dot(to_eye, to_eye));
  const __m256 eye_ok = _mm256_cmp_ps(eye_len, zero, _CMP_GT_OQ);
  const V3 fwd = splat(f.forward);
  const V3 v = select(eye_ok, scale(to_eye, _mm256_div_ps(onef, eye_len)), sub({zero, zero, zero}, fwd));
  const __m256 nl = _mm256_sqrt_ps(dot(nrm, nrm));
  nrm = select(_mm256_cmp_ps(nl, zero, _CMP_GT_OQ), scale(nrm, _mm256_div_ps(onef, nl)), v);
  const __m256 flip = _mm256_cmp_ps(dot(nrm, v), zero, _CMP_LT_OQ);
  nrm = select(flip, sub({zero, zero, zero}, nrm), nrm);
  const V3 Ka{_mm256_load_ps(ka[0]), _mm256_load_ps(ka[1]), _mm256_load_ps(ka[2])};
  const V3 Kd{_mm256_load_ps(kd[0]), _mm256_load_ps(kd[1]), _mm256_load_ps(kd[2])};
  const V3 Ks{_mm256_load_ps(ks[0]), _mm256_load_ps(ks[1]), _mm256_load_ps(ks[2])};
  const __m256 shininess = _mm256_load_ps(sh);
  V3 c{_mm256_mul_ps(_mm256_set1_ps(f.ambient[0]), Ka.x), _mm256_mul_ps(_mm256_set1_ps(f.ambient[1]), Ka.y),
       _mm256_mul_ps(_mm256_set1_ps(f.ambient[2]), Ka.z)};
  for (int li = 0; li < f.light_count; ++li) {
    V3 L;
    __m256 att = onef, spot = onef, valid = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
    const V3 dir = splat(f.dir[li]);
    if (f.kind[li] == 1) {
      L = sub({zero, zero, zero}, dir);
    } else {
      const V3 tl = sub(splat(f.pos[li]), p);
      const __m256 dist = _mm256_sqrt_ps(dot(tl, tl));
      valid = _mm256_cmp_ps(dist, zero, _CMP_GT_OQ);
      L = scale(tl, _mm256_div_ps(onef, dist));
      const __m256 denom = _mm256_add_ps(
          _mm256_add_ps(_mm256_set1_ps(f.att[li][0]), _mm256_mul_ps(_mm256_set1_ps(f.att[li][1]), dist)),
          _mm256_mul_ps(_mm256_mul_ps(_mm256_set1_ps(f.att[li][2]), dist), dist));
      att = _mm256_and_ps(_mm256_cmp_ps(denom, zero, _CMP_GT_OQ), _mm256_div_ps(onef, denom));
      if (f.kind[li] == 2) {
        const __m256 cos_angle = _mm256_sub_ps(zero, dot(dir, L));
        spot = _mm256_and_ps(_mm256_cmp_ps(cos_angle, _mm256_set1_ps(f.spot_cos[li]), _CMP_GE_OQ),
                             pow_ps(_mm256_max_ps(cos_angle, zero), _mm256_set1_ps(f.spot_exp[li])));
      }
    }
    const __m256 ndotl = dot(nrm, L);
    const __m256 sa = _mm256_mul_ps(spot, att);
    const __m256 active = _mm256_and_ps(
        valid, _mm256_and_ps(_mm256_cmp_ps(ndotl, zero, _CMP_GT_OQ), _mm256_cmp_ps(sa, zero, _CMP_GT_OQ)));
    if (_mm256_movemask_ps(active) == 0) continue;
    __m256 base;
    if (f.blinn) {
      V3 h{_mm256_add_ps(L.x, v.x), _mm256_add_ps(L.y, v.y), _mm256_add_ps(L.z, v.z)};
      h = scale(h, _mm256_div_ps(onef, _mm256_sqrt_ps(dot(h, h))));
      base = dot(nrm, h);
    } else {
      const __m256 two_nl = _mm256_mul_ps(_mm256_set1_ps(2.0f), ndotl);
      base = dot(sub(scale(nrm, two_nl), L), v);
    }
    const __m256 spec = pow_ps(_mm256_max_ps(base, zero), shininess);
    const V3 lc = splat(f.color[li]);
    const __m256 w = _mm256_and_ps(active, sa);
    c.x = _mm256_add_ps(c.x, _mm256_mul_ps(_mm256_mul_ps(w, lc.x), _mm256_add_ps(_mm256_mul_ps(Kd.x, ndotl),
                                                                                 _mm256_mul_ps(Ks.x, spec))));
    c.y = _mm256_add_ps(c.y, _mm256_mul_ps(_mm256_mul_ps(w, lc.y), _mm256_add_ps(_mm256_mul_ps(Kd.y, ndotl),
                                                                                 _mm256_mul_ps(Ks.y, spec))));
    c.z = _mm256_add_ps(c.z, _mm256_mul_ps(_mm256_mul_ps(w, lc.z), _mm256_add_ps(_mm256_mul_ps(Kd.z, ndotl),
                                                                                 _mm256_mul_ps(Ks.z, spec))));
  }
  if (f.cue) {
    const __m256 depth = dot(sub(p, eye), fwd);
    const float range = f.cue_far - f.cue_near;
    __m256 b = range > 0.0f
                   ? _mm256_div_ps(_mm256_sub_ps(_mm256_set1_ps(f.cue_far), depth), _mm256_set1_ps(range))
                   : onef;
    b = _mm256_min_ps(_mm256_max_ps(b, _mm256_set1_ps(f.cue_bmin)), onef);
    const __m256 ib = _mm256_sub_ps(onef, b);
    c.x = _mm256_add_ps(_mm256_mul_ps(b, c.x), _mm256_mul_ps(ib, _mm256_set1_ps(f.cue_color[0])));
    c.y = _mm256_add_ps(_mm256_mul_ps(b, c.y), _mm256_mul_ps(ib, _mm256_set1_ps(f.cue_color[1])));
    c.z = _mm256_add_ps(_mm256_mul_ps(b, c.z), _mm256_mul_ps(ib, _mm256_set1_ps(f.cue_color[2])));
  }
  const __m256i rgba = _mm256_or_si256(
      _mm256_or_si256(quantize(c.x), _mm256_slli_epi32(quantize(c.y), 8)),
      _mm256_or_si256(_mm256_slli_epi32(quantize(c.z), 16), _mm256_set1_epi32(int(0xff000000u))));
  alignas(32) std::uint32_t packed[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(packed), rgba);
  for (int i = 0; i < n; ++i) {
    for (std::uint32_t m = req[i].mask; m != 0; m &= m - 1) {
      std::memcpy(color + 4 * (std::size_t(req[i].sample) + std::size_t(__builtin_ctz(m))), &packed[i], 4);
    }
  }
}

}  // namespace cullkit::detail
