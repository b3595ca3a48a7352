#pragma once
// Internal: the span fill into MaskedOcclusionBuffer (masked_span_fill.hpp), written once over an
// 8-lane float type V (occlusion_lanes_*.hpp) for the setup and a row type R for the spans (V
// itself, or a 16-lane type solving two tile rows at once). Each translation unit includes it
// inside its own anonymous namespace after V, R and the 8 x 32-bit mask type B (it brings the
// shared setup): span_bits(start, end, x_lo) (lane r: the bits of columns start..end of the tile
// row starting at column x_lo, start and end integer-valued floats; empty when start > end),
// tile_cover(bits, h) (the 8 rows of tile row h of those: the value itself when R has 8 lanes)
// and the operations masked_update_tile() takes (masked_tile.hpp).
//
// The setup and the row spans are the per-pixel span fill's (occlusion_span_setup_kernel.hpp):
// the same pixel squares, proven inside the triangle. Per 32 x 8 tile the covered squares become
// the coverage mask, and the tile's depth is a lower bound of the per-pixel bounds over them:
// max(p x + (q y + R), floor) at the corner of the tile's part of the triangle's pixel box where
// the affine p x + q y is smallest, evaluated with the same float operations as the per-pixel
// fill at a pixel inside the buffer, which the setup's depth margin covers. The tile loop has no
// data-dependent branch (masked_update_tile()): on random triangles mispredicted jumps cost more
// than the work. A triangle updates each of its tiles once, so the order of its tiles (row by
// row, or two rows at a time) does not change the result.

#include "occlusion_span_setup_kernel.hpp"

/// The 8 mask rows of tile row h of a row type's span bits: for 8 lanes, the bits themselves.
template <class C>
C tile_cover(C cover, int) noexcept {
  return cover;
}

template <class V, class R = V>
MaskedSpanFillResult masked_span_fill(const glm::vec4* v, int count, const MaskedTiles& target) noexcept {
  // A local copy: stores through the tile words cannot alias it, so its fields stay in registers.
  const MaskedTiles tiles = target;
  constexpr int TW = masked_tile_width, TH = masked_tile_height;
  // Tile rows solved per step: R's lanes are pixel rows.
  constexpr int steps = R::lanes / TH;
  SpanTriangles st;
  span_setup<V>(v, count, tiles.width, tiles.height, tiles.near_w, st);
  MaskedSpanFillResult result;
  result.reference = st.reference;
  result.drawn = st.drawn;
  result.rejected = st.rejected;
  // Counted in a local: a field of the result would be read and written through memory per tile.
  std::uint64_t tiles_touched = 0;

  for (std::uint32_t draw_bits = st.draw; draw_bits != 0; draw_bits &= draw_bits - 1) {
    const int l = __builtin_ctz(draw_bits);
    const int row0 = static_cast<int>(st.ly0[l]), row1 = static_cast<int>(st.ly1[l]);
    const float p = st.lp[l], q = st.lq[l], r = st.lr[l], depth_floor = st.lfloor[l];
    const float x_first = st.lx0[l], x_last = st.lx1[l], y_first = st.ly0[l], y_last = st.ly1[l];
    const int tx0 = static_cast<int>(x_first) / TW, tx1 = static_cast<int>(x_last) / TW;
    bool covered_any = false;
    for (int ty = row0 / TH; ty <= row1 / TH; ty += steps) {
      R start, end;
      const std::uint32_t open = bits(span_rows<R>(st, l, ty, start, end));
      if (open == 0) continue;
      covered_any = true;
      // Rows past the triangle's last row have no span, so an open tile row lies in the buffer.
      bool row_open[steps];
      float qy[steps];
      for (int h = 0; h < steps; ++h) {
        row_open[h] = ((open >> (h * TH)) & 0xFFu) != 0u;
        // The covered squares lie in the triangle's box: columns x_first..x_last, and of this
        // tile row, rows y_first..y_last (the plane's smallest q y + R over them is at one end).
        const int y_lo = (ty + h) * TH;
        const float y_row = q >= 0.0f ? std::max(static_cast<float>(y_lo), y_first)
                                      : std::min(static_cast<float>(y_lo + TH - 1), y_last);
        qy[h] = q * y_row + r;
      }
      for (int tx = tx0; tx <= tx1; ++tx) {
        const std::size_t t = static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles.tiles_x) +
                              static_cast<std::size_t>(tx);
        const int x_lo = tx * TW;
        // The plane's smallest value over the covered part of the tile's columns, at one corner.
        const float x = p >= 0.0f ? std::max(x_first, static_cast<float>(x_lo))
                                  : std::min(x_last, static_cast<float>(x_lo + TW - 1));
        const float px = p * x;
        const auto cover = span_bits(start, end, x_lo);
        for (int h = 0; h < steps; ++h) {
          if (steps > 1 && !row_open[h]) continue;
          const float zt = std::max(px + qy[h], depth_floor);
          // (A tile nearer everywhere than zt is skipped inside, without a branch.)
          tiles_touched += masked_update_tile(tiles, t + static_cast<std::size_t>(h * tiles.tiles_x), tx,
                                              ty + h, tile_cover(cover, h), zt);
        }
      }
    }
    if (!covered_any) ++result.rejected;
  }
  result.tiles_touched = tiles_touched;
  return result;
}
