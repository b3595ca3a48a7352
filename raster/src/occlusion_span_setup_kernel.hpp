#pragma once
// Internal: the float setup and row spans shared by the span fills (occlusion_span_fill_kernel.hpp
// into the per-pixel OcclusionBuffer, masked_span_fill_kernel.hpp into the coverage-mask
// MaskedOcclusionBuffer), written once over an 8-lane float type V (occlusion_lanes_*.hpp). Each
// translation unit includes it inside its own anonymous namespace after V. The error bounds are
// derived in occlusion_span_fill.hpp; only IEEE-rounded operations are used, in one fixed order,
// so every V gives the same bits.

/// Eight triangles set up for drawing: lane l is triangle l.
struct SpanTriangles {
  static constexpr int L = occlusion_span_fill_lanes;
  std::uint32_t reference{0};  ///< Bit l: triangle l is left to the double-precision reference.
  std::uint32_t drawn{0};      ///< Triangles the float path handles (drawn or rejected).
  std::uint32_t rejected{0};   ///< Of those, the ones rejected at setup (no pixel square possible).
  std::uint32_t draw{0};       ///< Bit l: triangle l is to be rasterised.
  // Per edge k: a row's span bound is t = (b y + C) (-1 / a), capped; a flat edge keeps a row
  // when b y + C >= 0.
  alignas(32) float eb[3][L], ec[3][L], era[3][L], ecap[3][L], efloor[3][L], eflat[3][L];
  // Depth: a pixel's lower bound of 1/w is max(p x + (q y + r), floor); no stored value need
  // exceed cap (the nearest vertex, rounded up).
  alignas(32) float lp[L], lq[L], lr[L], lfloor[L], lcap[L];
  // The pixel squares inside the float bounding box: columns x0..x1, rows y0..y1.
  alignas(32) float lx0[L], lx1[L], ly0[L], ly1[L];
  float span_slack{0.0f};  ///< Outward slack of a row's span solve, pixels.
};

/// Sets up triangles 0..count-1 (count <= 8) of `v` (3 clip vertices each, perspective) for a
/// width x height target whose near plane is w = near_w (a triangle with a vertex nearer, or
/// non-finite, or beyond the guard band goes to `reference`).
template <class V>
void span_setup(const glm::vec4* v, int count, int width, int height, float near_w,
                SpanTriangles& st) noexcept {
  using M = typename V::mask;
  constexpr float coord_rel = 1.0f / 1048576.0f;           // 2^-20: vertex position bound (prefilter's)
  constexpr float eval_rel = 1.0f / 1048576.0f;            // 2^-20: 16 unit roundoffs of setup + evaluation
  constexpr float margin_scale = 1.0f + 1.0f / 262144.0f;  // covers the roundings of the margins
  constexpr float span_rel = 1.0f / 2097152.0f;            // 2^-21: the span solve's 3 roundings
  constexpr float flat_slope = 1.0f / 1099511627776.0f;    // 2^-40: |a| below is a flat edge
  constexpr float tiny = 1.0f / 16777216.0f;               // 2^-24: what a flat edge's slope adds
  constexpr float guard = 16384.0f;                        // pixels beyond the screen's centre
  constexpr float big = 16777216.0f;                       // 2^24: larger than any span bound
  constexpr float fmax = 3.40282347e38f;
  const float W = static_cast<float>(width), H = static_cast<float>(height);
  const float hw = 0.5f * W, hh = 0.5f * H;
  const V zero = V::splat(0.0f), one = V::splat(1.0f);
  const V vhw = V::splat(hw), vhh = V::splat(hh), vmax = V::splat(fmax);

  const float* base = &v[0].x;
  V X[3], Y[3], Z[3];
  V d = zero;
  M fast = V::first(count);
  for (int k = 0; k < 3; ++k) {
    const V x = V::gather(base + 4 * k, 12), y = V::gather(base + 4 * k + 1, 12);
    const V z = V::gather(base + 4 * k + 2, 12), w = V::gather(base + 4 * k + 3, 12);
    // Beyond the near plane and finite (false for NaN), else the reference decides.
    fast = mand(fast, mand(ge(w, V::splat(near_w)), mand(le(w, vmax), le(abs(z), vmax))));
    const V iw = one / w;
    const V qx = x * iw, qy = y * iw;
    X[k] = (qx + one) * vhw;
    Y[k] = (one - qy) * vhh;
    d = max(d, max(V::splat(coord_rel) * (abs(qx) + one) * vhw, V::splat(coord_rel) * (abs(qy) + one) * vhh));
    fast = mand(fast, mand(lt(abs(X[k] - vhw), V::splat(guard)), lt(abs(Y[k] - vhh), V::splat(guard))));
    Z[k] = iw;
  }
  const std::uint32_t fast_bits = bits(fast);
  st.reference = bits(V::first(count)) & ~fast_bits;
  st.drawn = static_cast<std::uint32_t>(__builtin_popcount(fast_bits));
  // Pixel squares inside the float bounding box: a necessary condition.
  const V xmin = min(min(X[0], X[1]), X[2]), xmax = max(max(X[0], X[1]), X[2]);
  const V ymin = min(min(Y[0], Y[1]), Y[2]), ymax = max(max(Y[0], Y[1]), Y[2]);
  const V ix0 = max(ceil(xmin), zero), ix1 = min(floor(xmax) - one, V::splat(W - 1.0f));
  const V jy0 = max(ceil(ymin), zero), jy1 = min(floor(ymax) - one, V::splat(H - 1.0f));
  const V dx1 = X[1] - X[0], dy1 = Y[1] - Y[0], dx2 = X[2] - X[0], dy2 = Y[2] - Y[0];
  const V area2 = dx1 * dy2 - dy1 * dx2;
  // Twice the area at least 4 (a unit square has area 1, the smallest triangle around it 2).
  const M drawable = mand(fast, mand(mand(le(ix0, ix1), le(jy0, jy1)), gt(abs(area2), V::splat(4.0f))));
  st.draw = bits(drawable);
  st.rejected = st.drawn - static_cast<std::uint32_t>(__builtin_popcount(st.draw));
  if (st.draw == 0) return;

  // Edges, oriented inside-positive: E_k = a px + b py + c through vertices k and k + 1.
  const V s = select(gt(area2, zero), one, V::splat(-1.0f));
  const V wide = V::splat(W + 2.0f), tall = V::splat(H + 2.0f);
  for (int k = 0; k < 3; ++k) {
    const int j = (k + 1) % 3;
    const V a = s * (Y[k] - Y[j]), b = s * (X[j] - X[k]);
    const V c = zero - (a * X[k] + b * Y[k]);
    const V mag = abs(a) * (wide + abs(X[k])) + abs(b) * (tall + abs(Y[k])) + abs(c);
    const V margin = (V::splat(eval_rel) * mag + V::splat(1.01f) * d * (abs(a) + abs(b)) + V::splat(tiny)) *
                     V::splat(margin_scale);
    // The constant at the worst corner of the pixel square [px, px + 1] x [py, py + 1].
    const V C = ((c + min(a, zero)) + min(b, zero)) - margin;
    const M left = gt(a, V::splat(flat_slope)), right = lt(a, V::splat(-flat_slope));
    const M sloped = mor(left, right);
    select(sloped, V::splat(-1.0f) / select(sloped, a, one), zero).store(st.era[k]);
    b.store(st.eb[k]);
    C.store(st.ec[k]);
    // A left edge bounds the span's start, a right edge its end: the other bound is capped away.
    select(left, V::splat(big), V::splat(-big)).store(st.ecap[k]);
    select(right, V::splat(-big), V::splat(big)).store(st.efloor[k]);
    // A flat edge (a ~ 0) keeps or drops whole rows: T >= 0.
    select(sloped, zero, one).store(st.eflat[k]);
  }

  // Plane of 1/w through the float vertices, measured at the vertices.
  const V inv_area = one / area2;
  const V dz1 = Z[1] - Z[0], dz2 = Z[2] - Z[0];
  V p = (dz1 * dy2 - dz2 * dy1) * inv_area, q = (dz2 * dx1 - dz1 * dx2) * inv_area;
  const V r = (Z[0] - p * X[0]) - q * Y[0];
  V eps = zero;
  for (int k = 0; k < 3; ++k) {
    const V pk = p * X[k], qk = q * Y[k];
    const V e = ((pk + qk) + r) - Z[k];
    eps = max(eps, abs(e) + V::splat(eval_rel) * (((abs(pk) + abs(qk)) + abs(r)) + Z[k]));
  }
  const V zmax = max(max(Z[0], Z[1]), Z[2]), zmin = min(min(Z[0], Z[1]), Z[2]);
  const V depth_margin = (V::splat(1.01f) * d * (abs(p) + abs(q)) + eps +
                          V::splat(eval_rel) * (abs(p) * wide + abs(q) * tall + abs(r) + zmax)) *
                         V::splat(margin_scale);
  V R = ((r + min(p, zero)) + min(q, zero)) - depth_margin;
  // An unusable plane (overflow, NaN) falls back to the farthest vertex alone.
  const M plane_ok = mand(lt(abs(p), vmax), mand(lt(abs(q), vmax), lt(abs(R), vmax)));
  p = select(plane_ok, p, zero), q = select(plane_ok, q, zero), R = select(plane_ok, R, zero);
  p.store(st.lp), q.store(st.lq), R.store(st.lr);
  (zmin * V::splat(1.0f - 1.0f / 4194304.0f)).store(st.lfloor);
  // No stored value exceeds the exact nearest vertex: tiles already nearer everywhere are kept.
  (zmax * V::splat(1.0f + 1.0f / 1048576.0f)).store(st.lcap);
  ix0.store(st.lx0), ix1.store(st.lx1), jy0.store(st.ly0), jy1.store(st.ly1);
  // The span solve t = T * (-1 / a) is within 2.01 u |t| of the exact bound, and it only matters
  // for |t| <= W + 2 (a bound farther out empties the row or is cut by the box either way), so
  // one outward slack of 2^-21 (W + 2) (eight unit roundoffs, the sum's own included) covers it.
  st.span_slack = span_rel * (W + 2.0f);
}

/// The spans of triangle l on the eight pixel rows ty * 8 + 0..7: row i covers the pixel
/// squares start[i]..end[i] (integer-valued); rows with no square get start > end. Returns the
/// rows with a span.
template <class V>
typename V::mask span_rows(const SpanTriangles& st, int l, int ty, V& start, V& end) noexcept {
  using M = typename V::mask;
  constexpr float big = 16777216.0f;
  const V zero = V::splat(0.0f);
  const V y = V::ramp(static_cast<float>(ty * 8));
  M valid = mand(ge(y, V::splat(st.ly0[l])), le(y, V::splat(st.ly1[l])));
  start = V::splat(st.lx0[l]);
  end = V::splat(st.lx1[l]);
  const V slack = V::splat(st.span_slack);
  for (int k = 0; k < 3; ++k) {
    const V T = V::splat(st.eb[k][l]) * y + V::splat(st.ec[k][l]);
    // A flat edge keeps or drops whole rows (its caps leave the span alone).
    if (st.eflat[k][l] != 0.0f) valid = mand(valid, ge(T, zero));
    // Never NaN (T and the reciprocal are finite); +-inf rounds to an empty or a full row.
    const V t = T * V::splat(st.era[k][l]);
    start = max(start, min(ceil(t + slack), V::splat(st.ecap[k][l])));
    end = min(end, max(floor(t - slack), V::splat(st.efloor[k][l])));
  }
  start = select(valid, start, V::splat(big));
  end = select(valid, end, V::splat(-big));
  return le(start, end);
}
