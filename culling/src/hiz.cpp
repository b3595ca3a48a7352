// Hi-Z max-depth pyramid.
#include <cullkit/culling/hiz.hpp>

#include <algorithm>
#include <limits>

namespace cullkit {

void HiZPyramid::build(std::span<const float> depth, int width, int height) {
  widths_.clear();
  heights_.clear();
  offsets_.clear();
  if (width <= 0 || height <= 0 ||
      depth.size() < static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
    return;
  }
  std::size_t total = 0;
  for (int w = width, h = height;; w = (w + 1) / 2, h = (h + 1) / 2) {
    widths_.push_back(w);
    heights_.push_back(h);
    offsets_.push_back(total);
    total += static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    if (w == 1 && h == 1) break;
  }
  if (data_.size() < total) data_.resize(total);
  std::copy_n(depth.begin(), static_cast<std::size_t>(width) * static_cast<std::size_t>(height),
              data_.begin());
  for (std::size_t k = 1; k < widths_.size(); ++k) {
    const int pw = widths_[k - 1], ph = heights_[k - 1], w = widths_[k], h = heights_[k];
    const float* src = data_.data() + offsets_[k - 1];
    float* dst = data_.data() + offsets_[k];
    for (int y = 0; y < h; ++y) {
      const int y0 = 2 * y, y1 = std::min(2 * y + 1, ph - 1);
      for (int x = 0; x < w; ++x) {
        const int x0 = 2 * x, x1 = std::min(2 * x + 1, pw - 1);
        const float a = std::max(src[y0 * pw + x0], src[y0 * pw + x1]);
        const float b = std::max(src[y1 * pw + x0], src[y1 * pw + x1]);
        dst[y * w + x] = std::max(a, b);
      }
    }
  }
}

float HiZPyramid::max_depth(int x0, int y0, int x1, int y1) const noexcept {
  if (widths_.empty()) return std::numeric_limits<float>::infinity();
  x0 = std::clamp(x0, 0, widths_[0] - 1);
  x1 = std::clamp(x1, 0, widths_[0] - 1);
  y0 = std::clamp(y0, 0, heights_[0] - 1);
  y1 = std::clamp(y1, 0, heights_[0] - 1);
  if (x1 < x0) std::swap(x0, x1);
  if (y1 < y0) std::swap(y0, y1);
  std::size_t k = 0;
  while (k + 1 < widths_.size() && (((x1 >> k) - (x0 >> k)) > 1 || ((y1 >> k) - (y0 >> k)) > 1)) ++k;
  const int w = widths_[k];
  const float* t = data_.data() + offsets_[k];
  const int ax = x0 >> k, bx = x1 >> k, ay = y0 >> k, by = y1 >> k;
  float m = -std::numeric_limits<float>::infinity();
  for (int y = ay; y <= by; ++y) {
    for (int x = ax; x <= bx; ++x) m = std::max(m, t[y * w + x]);
  }
  return m;
}

std::span<const float> HiZPyramid::level(int k) const noexcept {
  const auto i = static_cast<std::size_t>(k);
  return {data_.data() + offsets_[i],
          static_cast<std::size_t>(widths_[i]) * static_cast<std::size_t>(heights_[i])};
}

}  // namespace cullkit
