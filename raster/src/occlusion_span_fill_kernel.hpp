#pragma once
// Internal: the span fill (occlusion_span_fill.hpp), written once over an 8-lane float type V
// (scalar loops, SSE4.1 pairs or AVX2). Each translation unit includes it inside its own
// anonymous namespace after defining V, its mask type and operations:
//   V::splat, V::ramp (base + 0..7), V::gather (lane l reads base[l * stride]), V::load, store,
//   + - * /, abs, min, max (x86 semantics: the second operand when unordered), ceil, floor,
//   ge, gt, le, lt (false when unordered), mand, mor, select, bits (lane mask as 8 bits),
//   V::first (lanes 0..count-1), reduce_min, reduce_max.
// Only IEEE-rounded operations are used, in one fixed order, so every V gives the same bits.
// The error bounds are derived in occlusion_span_fill.hpp.

template <class V>
OcclusionSpanFillResult span_fill(const glm::vec4* v, int count, const OcclusionSpanFillTarget& tg) noexcept {
  using M = typename V::mask;
  constexpr int L = occlusion_span_fill_lanes;
  constexpr float coord_rel = 1.0f / 1048576.0f;           // 2^-20: vertex position bound (prefilter's)
  constexpr float eval_rel = 1.0f / 1048576.0f;            // 2^-20: 16 unit roundoffs of setup + evaluation
  constexpr float margin_scale = 1.0f + 1.0f / 262144.0f;  // covers the roundings of the margins
  constexpr float span_rel = 1.0f / 2097152.0f;            // 2^-21: the span solve's 3 roundings
  constexpr float flat_slope = 1.0f / 1099511627776.0f;    // 2^-40: |a| below is a flat edge
  constexpr float tiny = 1.0f / 16777216.0f;               // 2^-24: what a flat edge's slope adds
  constexpr float guard = 16384.0f;                        // pixels beyond the screen's centre
  constexpr float big = 16777216.0f;                       // 2^24: larger than any span bound
  constexpr float fmax = 3.40282347e38f;
  const float W = static_cast<float>(tg.width), H = static_cast<float>(tg.height);
  const float hw = 0.5f * W, hh = 0.5f * H;
  const V zero = V::splat(0.0f), one = V::splat(1.0f);
  const V vhw = V::splat(hw), vhh = V::splat(hh), vmax = V::splat(fmax);
  OcclusionSpanFillResult result;

  // Setup: lane l is triangle l.
  const float* base = &v[0].x;
  V X[3], Y[3], Z[3];
  V d = zero;
  M fast = V::first(count);
  for (int k = 0; k < 3; ++k) {
    const V x = V::gather(base + 4 * k, 12), y = V::gather(base + 4 * k + 1, 12);
    const V z = V::gather(base + 4 * k + 2, 12), w = V::gather(base + 4 * k + 3, 12);
    // Beyond the near plane and finite (false for NaN), else the reference decides.
    fast = mand(fast, mand(ge(w, V::splat(tg.near_w)), mand(le(w, vmax), le(abs(z), vmax))));
    const V iw = one / w;
    const V qx = x * iw, qy = y * iw;
    X[k] = (qx + one) * vhw;
    Y[k] = (one - qy) * vhh;
    d = max(d, max(V::splat(coord_rel) * (abs(qx) + one) * vhw, V::splat(coord_rel) * (abs(qy) + one) * vhh));
    fast = mand(fast, mand(lt(abs(X[k] - vhw), V::splat(guard)), lt(abs(Y[k] - vhh), V::splat(guard))));
    Z[k] = iw;
  }
  const std::uint32_t fast_bits = bits(fast);
  result.reference = bits(V::first(count)) & ~fast_bits;
  result.drawn = static_cast<std::uint32_t>(__builtin_popcount(fast_bits));
  // Pixel squares inside the float bounding box: a necessary condition.
  const V xmin = min(min(X[0], X[1]), X[2]), xmax = max(max(X[0], X[1]), X[2]);
  const V ymin = min(min(Y[0], Y[1]), Y[2]), ymax = max(max(Y[0], Y[1]), Y[2]);
  const V ix0 = max(ceil(xmin), zero), ix1 = min(floor(xmax) - one, V::splat(W - 1.0f));
  const V jy0 = max(ceil(ymin), zero), jy1 = min(floor(ymax) - one, V::splat(H - 1.0f));
  const V dx1 = X[1] - X[0], dy1 = Y[1] - Y[0], dx2 = X[2] - X[0], dy2 = Y[2] - Y[0];
  const V area2 = dx1 * dy2 - dy1 * dx2;
  // Twice the area at least 4 (a unit square has area 1, the smallest triangle around it 2).
  const M drawable = mand(fast, mand(mand(le(ix0, ix1), le(jy0, jy1)), gt(abs(area2), V::splat(4.0f))));
  std::uint32_t draw_bits = bits(drawable);
  result.rejected = result.drawn - static_cast<std::uint32_t>(__builtin_popcount(draw_bits));
  if (draw_bits == 0) return result;

  // Edges, oriented inside-positive: E_k = a px + b py + c through vertices k and k + 1.
  const V s = select(gt(area2, zero), one, V::splat(-1.0f));
  const V wide = V::splat(W + 2.0f), tall = V::splat(H + 2.0f);
  alignas(32) float eb[3][L], ec[3][L], era[3][L], ecap[3][L], efloor[3][L], eflat[3][L];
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
    select(sloped, V::splat(-1.0f) / select(sloped, a, one), zero).store(era[k]);
    b.store(eb[k]);
    C.store(ec[k]);
    // A left edge bounds the span's start, a right edge its end: the other bound is capped away.
    select(left, V::splat(big), V::splat(-big)).store(ecap[k]);
    select(right, V::splat(-big), V::splat(big)).store(efloor[k]);
    // A flat edge (a ~ 0) keeps or drops whole rows: T >= 0.
    select(sloped, zero, one).store(eflat[k]);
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
  alignas(32) float lp[L], lq[L], lr[L], lfloor[L], lcap[L], lx0[L], lx1[L], ly0[L], ly1[L];
  p.store(lp), q.store(lq), R.store(lr);
  (zmin * V::splat(1.0f - 1.0f / 4194304.0f)).store(lfloor);
  // No stored value exceeds the exact nearest vertex: tiles already nearer everywhere are kept.
  (zmax * V::splat(1.0f + 1.0f / 1048576.0f)).store(lcap);
  ix0.store(lx0), ix1.store(lx1), jy0.store(ly0), jy1.store(ly1);

  // Raster: per triangle, eight pixel rows (one tile row) at a time, lanes = rows.
  const V vbig = V::splat(big), vnbig = V::splat(-big);
  // The span solve t = T * (-1 / a) is within 2.01 u |t| of the exact bound, and it only matters
  // for |t| <= W + 2 (a bound farther out empties the row or is cut by the box either way), so
  // one outward slack of 2^-21 (W + 2) (eight unit roundoffs, the sum's own included) covers it.
  const V span_slack = V::splat(span_rel * (W + 2.0f));
  while (draw_bits != 0) {
    const int l = __builtin_ctz(draw_bits);
    draw_bits &= draw_bits - 1;
    const int row0 = static_cast<int>(ly0[l]), row1 = static_cast<int>(ly1[l]);
    const V first_row = V::splat(ly0[l]), last_row = V::splat(ly1[l]);
    const V box0 = V::splat(lx0[l]), box1 = V::splat(lx1[l]);
    const V plane_q = V::splat(lq[l]), plane_r = V::splat(lr[l]), plane_p = V::splat(lp[l]);
    const V depth_floor = V::splat(lfloor[l]);
    bool covered_any = false;
    for (int ty = row0 / 8; ty <= row1 / 8; ++ty) {
      const V y = V::ramp(static_cast<float>(ty * 8));
      M valid = mand(ge(y, first_row), le(y, last_row));
      V start = box0, end = box1;
      for (int k = 0; k < 3; ++k) {
        const V T = V::splat(eb[k][l]) * y + V::splat(ec[k][l]);
        // A flat edge keeps or drops whole rows (its caps leave the span alone).
        if (eflat[k][l] != 0.0f) valid = mand(valid, ge(T, zero));
        // Never NaN (T and the reciprocal are finite); +-inf rounds to an empty or a full row.
        const V t = T * V::splat(era[k][l]);
        start = max(start, min(ceil(t + span_slack), V::splat(ecap[k][l])));
        end = min(end, max(floor(t - span_slack), V::splat(efloor[k][l])));
      }
      start = select(valid, start, vbig);
      end = select(valid, end, vnbig);
      const M open = le(start, end);
      if (bits(open) == 0) continue;
      covered_any = true;
      alignas(32) float rs[L], re[L], rq[L];
      start.store(rs), end.store(re);
      // Per row: q y + R, so a pixel's bound is max(p x + (q y + R), floor).
      (plane_q * y + plane_r).store(rq);
      const int tx0 = static_cast<int>(reduce_min(select(open, start, vbig))) / 8;
      const int tx1 = static_cast<int>(reduce_max(select(open, end, vnbig))) / 8;
      for (int tx = tx0; tx <= tx1; ++tx) {
        const std::size_t t = static_cast<std::size_t>(ty) * static_cast<std::size_t>(tg.tiles_x) +
                              static_cast<std::size_t>(tx);
        // No row's span reaches this tile's columns (the corners of a slanted triangle's box),
        // or the tile is nearer everywhere than the triangle can be: nothing would change.
        const float x_lo = static_cast<float>(tx * 8);
        if (bits(mand(le(start, V::splat(x_lo + 7.0f)), ge(end, V::splat(x_lo)))) == 0) continue;
        if (!(tg.tile_min[t] < lcap[l])) continue;
        float* tile = tg.inverse_depth + t * 64;
        const V xs = V::ramp(static_cast<float>(tx * 8));
        if (tg.tile_dirty[t] == 0) {
          // First write of the frame to this tile (begin() clears lazily), as
          // OcclusionBuffer::clear_tile writes it.
          clear_tile_pixels(tile, tx, ty, tg.width, tg.height);
          tg.tile_dirty[t] = 1;
        }
        const V px = plane_p * xs;
        V lowest = V::splat(__builtin_inff());
        // Every row's span holding the tile's eight columns: no masks (the same values).
        if (bits(mand(le(start, V::splat(x_lo)), ge(end, V::splat(x_lo + 7.0f)))) == 0xffu) {
          for (int row = 0; row < 8; ++row) {
            const V now = max(V::load(tile + 8 * row), max(px + V::splat(rq[row]), depth_floor));
            now.store(tile + 8 * row);
            lowest = min(lowest, now);
          }
        } else {
          for (int row = 0; row < 8; ++row) {
            const M in = mand(ge(xs, V::splat(rs[row])), le(xs, V::splat(re[row])));
            const V bound = max(px + V::splat(rq[row]), depth_floor);
            const V old = V::load(tile + 8 * row);
            const V now = select(in, max(old, bound), old);
            now.store(tile + 8 * row);
            lowest = min(lowest, now);
          }
        }
        tg.tile_min[t] = reduce_min(lowest);
        ++result.tiles_touched;
      }
    }
    if (!covered_any) ++result.rejected;
  }
  return result;
}
