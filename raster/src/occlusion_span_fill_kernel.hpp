#pragma once
// Internal: the span fill (occlusion_span_fill.hpp) into the per-pixel OcclusionBuffer, written
// once over an 8-lane float type V (occlusion_lanes_*.hpp: scalar loops, SSE4.1 pairs or AVX2).
// Each translation unit includes it inside its own anonymous namespace after V; it brings
// occlusion_span_setup_kernel.hpp (the setup and row spans it shares with the masked fill). V's
// operations: V::splat, V::ramp (base + 0..7), V::gather (lane l reads base[l * stride]), V::load,
// store, + - * /, abs, min, max (x86 semantics: the second operand when unordered), ceil, floor,
// ge, gt, le, lt (false when unordered), mand, mor, select, bits (lane mask as 8 bits),
// V::first (lanes 0..count-1), reduce_min, reduce_max.
// Only IEEE-rounded operations are used, in one fixed order, so every V gives the same bits.

#include "occlusion_span_setup_kernel.hpp"

template <class V>
OcclusionSpanFillResult span_fill(const glm::vec4* v, int count, const OcclusionSpanFillTarget& tg) noexcept {
  using M = typename V::mask;
  constexpr int L = occlusion_span_fill_lanes;
  constexpr float big = 16777216.0f;  // 2^24: larger than any span bound
  SpanTriangles st;
  span_setup<V>(v, count, tg.width, tg.height, tg.near_w, st);
  OcclusionSpanFillResult result;
  result.reference = st.reference;
  result.drawn = st.drawn;
  result.rejected = st.rejected;

  // Raster: per triangle, eight pixel rows (one tile row) at a time, lanes = rows.
  const V vbig = V::splat(big), vnbig = V::splat(-big);
  for (std::uint32_t draw_bits = st.draw; draw_bits != 0; draw_bits &= draw_bits - 1) {
    const int l = __builtin_ctz(draw_bits);
    const int row0 = static_cast<int>(st.ly0[l]), row1 = static_cast<int>(st.ly1[l]);
    const V plane_q = V::splat(st.lq[l]), plane_r = V::splat(st.lr[l]), plane_p = V::splat(st.lp[l]);
    const V depth_floor = V::splat(st.lfloor[l]);
    bool covered_any = false;
    for (int ty = row0 / 8; ty <= row1 / 8; ++ty) {
      V start, end;
      const M open = span_rows<V>(st, l, ty, start, end);
      if (bits(open) == 0) continue;
      covered_any = true;
      const V y = V::ramp(static_cast<float>(ty * 8));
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
        if (!(tg.tile_min[t] < st.lcap[l])) continue;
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
