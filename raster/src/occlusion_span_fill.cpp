// OcclusionBuffer::draw_spans: draw_clip's perspective path. Batches of eight triangles go to the
// span fill (occlusion_span_fill.hpp) of the buffer's SIMD level; the triangles it does not take
// (crossing the near plane, non-finite, far outside the screen) go to the double-precision
// reference, draw_triangle. Max-combining is order-independent, so the result does not depend
// on which of the two draws a triangle first.
#include "occlusion_span_fill.hpp"

#include <cullkit/raster/occlusion_buffer.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cullkit {

void OcclusionBuffer::draw_spans(std::span<const glm::vec4> clip) {
  constexpr int lanes = detail::occlusion_span_fill_lanes;
  // The reference's tightened near plane, rounded up to float.
  const double near = static_cast<double>(near_) * (1.0 + 1e-6);
  float near_w = static_cast<float>(near);
  if (static_cast<double>(near_w) < near)
    near_w = std::nextafter(near_w, std::numeric_limits<float>::infinity());
  const detail::OcclusionSpanFillTarget target{
      inverse_depth_.data(), tile_min_.data(), tile_dirty_.data(), width_, height_, tiles_x_, near_w};
  using Fill =
      detail::OcclusionSpanFillResult (*)(const glm::vec4*, int, const detail::OcclusionSpanFillTarget&);
  Fill fill = detail::occlusion_span_fill_scalar;
  if (simd_ == SimdLevel::avx2 || simd_ == SimdLevel::avx512) {
    fill = detail::occlusion_span_fill_avx2;
  } else if (simd_ == SimdLevel::sse41) {
    fill = detail::occlusion_span_fill_sse41;
  }
  const bool none[3] = {false, false, false};
  for (std::size_t t = 0; t < clip.size(); t += 3 * lanes) {
    const std::size_t count = std::min<std::size_t>(lanes, (clip.size() - t) / 3);
    const glm::vec4* v = clip.data() + t;
    // The last batch is padded (the kernel reads eight triangles; lanes past `count` are idle).
    glm::vec4 padded[3 * lanes];
    if (count < lanes) {
      std::fill(std::copy(v, v + 3 * count, padded), padded + 3 * lanes, glm::vec4(0.0f));
      v = padded;
    }
    const detail::OcclusionSpanFillResult r = fill(v, static_cast<int>(count), target);
    stats_.triangles += r.drawn;
    stats_.rejected += r.rejected;
    stats_.tiles_touched += r.tiles_touched;
    for (std::uint32_t left = r.reference; left != 0; left &= left - 1) {
      const int l = __builtin_ctz(left);
      // Perspective clip coordinates are the caller's, exact: no coverage slack.
      draw_triangle(v + 3 * l, v + 3 * l, none, 0.0);
    }
  }
}

}  // namespace cullkit
