#pragma once
// Internal: how an OcclusionBuffer tile is cleared on its first write of a frame (begin() only
// marks tiles clean). One definition for OcclusionBuffer::clear_tile and the span-fill kernels,
// which must write the same bits. `static`: every translation unit gets its own copy compiled
// with its own flags, so the kernels built with -msse4.1 / -mavx2 inline it with their vector
// stores and no differently compiled copy can be picked for another unit (no ODR clash).
#include <limits>

namespace cullkit::detail {

/// Writes the 64 pixels of the 8 x 8 tile (tile_x, tile_y) at `tile` empty: inverse depth 0
/// inside the width x height buffer, +inf beyond it (edge tiles), so that those pixels never
/// lower the tile's minimum. Written as one row pattern stored eight times, not as a fill of
/// zeros, which compilers turn into `rep stos`: its stores do not forward to the loads that
/// follow at once in the span fill (measured 4-10% slower there at 1920x1080).
static inline void clear_tile_pixels(float* tile, int tile_x, int tile_y, int width, int height) noexcept {
  constexpr int size = 8;
  constexpr float inf = std::numeric_limits<float>::infinity();
  float row[size];
  for (int x = 0; x < size; ++x) row[x] = tile_x * size + x < width ? 0.0f : inf;
  for (int y = 0; y < size; ++y) {
    const bool inside_y = tile_y * size + y < height;
    for (int x = 0; x < size; ++x) tile[y * size + x] = inside_y ? row[x] : inf;
  }
}

}  // namespace cullkit::detail
