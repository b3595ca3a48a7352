#pragma once
// Internal: the tiles of MaskedOcclusionBuffer (masked_occlusion_buffer.hpp) and their update,
// shared by the float span fill (masked_span_fill_kernel.hpp) and the double-precision reference
// (masked_reference_triangle.cpp). `static`: each unit compiles its own copy with its own flags.
//
// A tile is 32 x 8 pixels: a coverage mask (8 rows of 32 bits, bit i = column i) and two lower
// bounds of 1/w (larger = nearer): z0 for every pixel of the tile, z1 for the pixels in the
// mask, so pixel value = in mask ? max(z0, z1) : z0, each a lower bound of the inverse depth of
// the nearest occluder covering the whole pixel square (0 = empty). The update is the merge of
// Andersson, Hasselgren and Akenine-Moeller, "Masked Software Occlusion Culling" (HPG 2016),
// written for lower bounds: every rule keeps each pixel's value a lower bound (below).
#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>

namespace cullkit::detail {

/// Pixels per tile row and rows per tile.
inline constexpr int masked_tile_width = 32;
inline constexpr int masked_tile_height = 8;

/// 32-bit words per tile: 8 mask rows, z0 and z1 (float bits), padding to one 64-byte cache
/// line, so an update touches one line.
inline constexpr int masked_tile_words = 16;
/// Word index of z0 (lower bound of 1/w of every pixel) and z1 (of the pixels in the mask).
inline constexpr int masked_z0_word = 8;
inline constexpr int masked_z1_word = 9;

/// Reads a tile's z0 or z1 (word masked_z0_word or masked_z1_word).
static inline float masked_depth_word(const std::uint32_t* tile, int word) noexcept {
  return std::bit_cast<float>(tile[word]);
}

/// The buffer a masked draw writes: tile t at words + t * masked_tile_words (64-byte aligned).
struct MaskedTiles {
  std::uint32_t* words{nullptr};  ///< The tiles.
  int width{0};                   ///< Buffer width in pixels.
  int height{0};                  ///< Buffer height in pixels.
  int tiles_x{0};                 ///< Tiles per row.
  float near_w{0.0f};             ///< A float >= the near plane (the span fill's fast-path test).
};

/// Bits of the pixels x0..x1 (inclusive) in the tile row starting at column x_lo.
static inline std::uint32_t masked_span_bits(int x0, int x1, int x_lo) noexcept {
  const int s = std::max(x0 - x_lo, 0), e = std::min(x1 - x_lo + 1, masked_tile_width);
  if (e <= s) return 0u;
  return static_cast<std::uint32_t>((std::uint64_t{1} << e) - (std::uint64_t{1} << s));
}

/// A tile's 8 mask rows as plain integers: the scalar type B of masked_update_tile() (the SIMD
/// kernels bring their own, with the same operations: load, store, |, none, clear_if, all_set).
struct MaskRows {
  std::uint32_t v[masked_tile_height];
  static MaskRows load(const std::uint32_t* p) noexcept {
    MaskRows r;
    for (int i = 0; i < masked_tile_height; ++i) r.v[i] = p[i];
    return r;
  }
  void store(std::uint32_t* p) const noexcept {
    for (int i = 0; i < masked_tile_height; ++i) p[i] = v[i];
  }
  friend MaskRows operator|(MaskRows a, MaskRows b) noexcept {
    for (int i = 0; i < masked_tile_height; ++i) a.v[i] |= b.v[i];
    return a;
  }
  friend bool none(MaskRows a) noexcept {
    std::uint32_t any = 0;
    for (std::uint32_t x : a.v) any |= x;
    return any == 0;
  }
  friend MaskRows clear_if(MaskRows a, bool c) noexcept {
    for (std::uint32_t& x : a.v) x = c ? 0u : x;
    return a;
  }
  friend bool all_set(MaskRows a) noexcept {
    std::uint32_t all = ~0u;
    for (std::uint32_t x : a.v) all &= x;
    return all == ~0u;
  }
};

/// The bits of tile (tx, ty) outside the width x height buffer (columns and rows past its edge),
/// which count as covered when a tile is tested full.
static inline void masked_outside_rows(int tx, int ty, int width, int height, std::uint32_t* rows) noexcept {
  const int cols = width - tx * masked_tile_width;
  const std::uint32_t outside =
      cols >= masked_tile_width ? 0u : ~static_cast<std::uint32_t>((std::uint64_t{1} << cols) - 1u);
  const int inside_rows = height - ty * masked_tile_height;
  for (int r = 0; r < masked_tile_height; ++r) rows[r] = r < inside_rows ? outside : ~0u;
}

/// c ? a : b on float bits, with no branch (compilers turn ?: on floats into jumps, and which
/// way a tile goes is data, not pattern: mispredicted, they cost more than the whole update).
static inline std::uint32_t masked_select(bool c, float a, float b) noexcept {
  const std::uint32_t m = 0u - static_cast<std::uint32_t>(c);
  return (std::bit_cast<std::uint32_t>(a) & m) | (std::bit_cast<std::uint32_t>(b) & ~m);
}

/// Merges coverage `cover` (8 rows) at lower bound `zt` into tile t (tile column tx, row ty).
/// Returns whether the tile changed.
///  * zt <= z0: every pixel already holds at least zt; nothing to do.
///  * An empty mask takes (cover, zt).
///  * Else the new layer either joins the working layer (mask | cover at min(z1, zt): each of
///    those pixels is covered by one of the two, so holds at least the smaller bound) or, when zt
///    lies nearer to z0 than to z1 (joining would lower the working layer more than the new
///    layer gains over z0), replaces it (mask = cover at zt; the old mask's other pixels fall back
///    to z0, still a lower bound).
///  * A mask covering every pixel of the tile inside the buffer becomes the new z0 (each pixel
///    holds at least z1 then) and empties.
template <class B>
static inline bool masked_update_tile(const MaskedTiles& tiles, std::size_t t, int tx, int ty, B cover,
                                      float zt) noexcept {
  std::uint32_t* tile = tiles.words + t * masked_tile_words;
  const float z0 = masked_depth_word(tile, masked_z0_word);
  const float z1 = masked_depth_word(tile, masked_z1_word);
  const B old = B::load(tile);
  // Bitwise logic and selects only: no data-dependent branch.
  const bool skip = !(zt > z0) | none(cover);
  const bool replace = (!skip) & (none(old) | ((zt < z1) & (z1 - zt > zt - z0)));
  // Skipped: the old mask unchanged (replace is false, the cover dropped).
  const B mask = clear_if(old, replace) | clear_if(cover, skip);
  const float z1_new = std::bit_cast<float>(
      masked_select(skip, z1, std::bit_cast<float>(masked_select(replace, zt, std::min(z1, zt)))));
  B full = mask;
  if ((tx + 1) * masked_tile_width > tiles.width || (ty + 1) * masked_tile_height > tiles.height) {
    std::uint32_t out[masked_tile_height];
    masked_outside_rows(tx, ty, tiles.width, tiles.height, out);
    full = mask | B::load(out);
  }
  // A stored mask is never full (it would have merged), so a skipped tile never merges here.
  const bool merged = all_set(full);
  clear_if(mask, merged).store(tile);
  tile[masked_z0_word] = masked_select(merged, z1_new, z0);
  tile[masked_z1_word] = masked_select(merged, 0.0f, z1_new);
  return !skip;
}

}  // namespace cullkit::detail
