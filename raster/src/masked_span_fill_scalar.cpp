// Scalar reference build of the masked span fill (masked_span_fill.hpp; body in masked_span_fill_kernel.hpp).
#include "masked_span_fill.hpp"

#include <cmath>

#include <algorithm>
#include <cstddef>

namespace cullkit::detail {
namespace {

#include "occlusion_lanes_scalar.hpp"

// The mask rows: plain integers (masked_tile.hpp).
using B = MaskRows;
inline B span_bits(V start, V end, int x_lo) noexcept {
  B b;
  for (int r = 0; r < masked_tile_height; ++r) {
    b.v[r] = masked_span_bits(static_cast<int>(start.v[r]), static_cast<int>(end.v[r]), x_lo);
  }
  return b;
}

#include "masked_span_fill_kernel.hpp"

}  // namespace

MaskedSpanFillResult masked_span_fill_scalar(const glm::vec4* v, int count,
                                             const MaskedTiles& tiles) noexcept {
  return masked_span_fill<V>(v, count, tiles);
}

}  // namespace cullkit::detail
