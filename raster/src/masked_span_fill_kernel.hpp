#pragma once
// Internal: the span fill into MaskedOcclusionBuffer (masked_span_fill.hpp), written once over an
// 8-lane float type V (occlusion_lanes_*.hpp). Each translation unit includes it inside its own
// anonymous namespace after V and the 8 x 32-bit mask type B (it brings the shared setup):
// span_bits(start, end, x_lo) (lane r: the bits of columns start..end of the tile row starting at
// column x_lo, start and end integer-valued floats; empty when start > end) and the operations
// masked_update_tile() takes (masked_tile.hpp).
//
// The setup and the row spans are the per-pixel span fill's (occlusion_span_setup_kernel.hpp):
// the same pixel squares, proven inside the triangle. Per 32 x 8 tile the covered squares become
// the coverage mask, and the tile's depth is a lower bound of the per-pixel bounds over them:
// max(p x + (q y + R), floor) at the corner of the covered squares' bounding rectangle where the
// affine p x + q y is smallest, evaluated with the same float operations as the per-pixel fill
// at a pixel inside the buffer, which the setup's depth margin covers.

#include "occlusion_span_setup_kernel.hpp"

template <class V>
MaskedSpanFillResult masked_span_fill(const glm::vec4* v, int count, const MaskedTiles& tiles) noexcept {
  using M = typename V::mask;
  constexpr float big = 16777216.0f;  // 2^24: larger than any span bound
  constexpr int TW = masked_tile_width;
  SpanTriangles st;
  span_setup<V>(v, count, tiles.width, tiles.height, tiles.near_w, st);
  MaskedSpanFillResult result;
  result.reference = st.reference;
  result.drawn = st.drawn;
  result.rejected = st.rejected;

  const V vbig = V::splat(big), vnbig = V::splat(-big);
  for (std::uint32_t draw_bits = st.draw; draw_bits != 0; draw_bits &= draw_bits - 1) {
    const int l = __builtin_ctz(draw_bits);
    const int row0 = static_cast<int>(st.ly0[l]), row1 = static_cast<int>(st.ly1[l]);
    const float p = st.lp[l], q = st.lq[l], r = st.lr[l], depth_floor = st.lfloor[l], cap = st.lcap[l];
    bool covered_any = false;
    for (int ty = row0 / 8; ty <= row1 / 8; ++ty) {
      V start, end;
      const M open = span_rows<V>(st, l, ty, start, end);
      if (bits(open) == 0) continue;
      covered_any = true;
      // The tile row's covered squares lie in columns x_first..x_last and rows y_first..y_last.
      const float x_first = reduce_min(select(open, start, vbig)),
                  x_last = reduce_max(select(open, end, vnbig));
      const std::uint32_t rows = bits(open);
      const float y_row =
          static_cast<float>(ty * 8 + (q >= 0.0f ? __builtin_ctz(rows) : 31 - __builtin_clz(rows)));
      const float qy = q * y_row + r;  // the plane's smallest q y + R over those rows
      const int tx0 = static_cast<int>(x_first) / TW, tx1 = static_cast<int>(x_last) / TW;
      for (int tx = tx0; tx <= tx1; ++tx) {
        const std::size_t t = static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles.tiles_x) +
                              static_cast<std::size_t>(tx);
        // The tile is nearer everywhere than the triangle can be: nothing would change.
        if (!(masked_depth_word(tiles.words + t * masked_tile_words, masked_z0_word) < cap)) continue;
        const int x_lo = tx * TW;
        // The plane's smallest value over the covered part of the tile's columns, at one corner.
        const float x = p >= 0.0f ? std::max(x_first, static_cast<float>(x_lo))
                                  : std::min(x_last, static_cast<float>(x_lo + TW - 1));
        const float zt = std::max(p * x + qy, depth_floor);
        if (masked_update_tile(tiles, t, tx, ty, span_bits(start, end, x_lo), zt)) ++result.tiles_touched;
      }
    }
    if (!covered_any) ++result.rejected;
  }
  return result;
}
