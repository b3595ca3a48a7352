#pragma once
// Internal: read_depth() of the occlusion buffers (OcclusionBuffer, MaskedOcclusionBuffer), written
// once: every pixel's depth_at() row-major into a caller-sized span.
#include <cstddef>
#include <span>

namespace cullkit::detail {

/// Copies buffer.depth_at(x, y) row-major into `out`; false (nothing written) on a size mismatch.
template <class Buffer>
bool read_depth_rows(const Buffer& buffer, std::span<float> out) noexcept {
  const int w = buffer.width(), h = buffer.height();
  if (out.size() != static_cast<std::size_t>(w) * static_cast<std::size_t>(h)) return false;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      out[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x)] =
          buffer.depth_at(x, y);
    }
  }
  return true;
}

}  // namespace cullkit::detail
