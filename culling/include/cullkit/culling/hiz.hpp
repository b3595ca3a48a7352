#pragma once
// Hierarchical max-depth pyramid (Hi-Z) over a farthest-depth occluder buffer. Level 0 is the
// buffer; texel i of level k+1 holds the maximum of texels 2i and 2i+1 (in x and y, clamped at
// odd edges) of level k, so it bounds from above every level-0 pixel in
// [i 2^(k+1), (i+1) 2^(k+1)). A rectangle query picks the finest level where the rectangle spans
// at most 2 x 2 texels and returns their maximum: never smaller than the true maximum over the
// rectangle (conservative for occlusion: "occluded" needs nearest occludee depth > this value).
#include <cstdint>
#include <span>
#include <vector>

namespace cullkit {

/// Max-depth mip pyramid; storage is reused across builds (no allocation once sized).
class HiZPyramid {
 public:
  /// Rebuilds from a row-major width x height buffer (depth.size() >= width * height).
  void build(std::span<const float> depth, int width, int height);
  /// Maximum depth over the inclusive pixel rectangle [x0, x1] x [y0, y1] (clamped to the
  /// buffer); +inf when the rectangle is empty after clamping is impossible (callers clamp).
  [[nodiscard]] float max_depth(int x0, int y0, int x1, int y1) const noexcept;
  /// Number of levels (0 before the first build).
  [[nodiscard]] int levels() const noexcept { return static_cast<int>(widths_.size()); }
  /// Width of level k.
  [[nodiscard]] int width(int level) const noexcept { return widths_[static_cast<std::size_t>(level)]; }
  /// Height of level k.
  [[nodiscard]] int height(int level) const noexcept { return heights_[static_cast<std::size_t>(level)]; }
  /// Texels of level k, row-major.
  [[nodiscard]] std::span<const float> level(int k) const noexcept;
  /// Bytes reserved.
  [[nodiscard]] std::size_t capacity_bytes() const noexcept { return data_.capacity() * sizeof(float); }

 private:
  std::vector<float> data_;
  std::vector<int> widths_, heights_;
  std::vector<std::size_t> offsets_;
};

}  // namespace cullkit
