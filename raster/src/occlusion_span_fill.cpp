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
  detail::for_each_span_batch(clip, [&](const glm::vec4* v, int count) {
    const detail::OcclusionSpanFillResult r = fill(v, count, target);
    stats_.triangles += r.drawn;
    stats_.rejected += r.rejected;
    stats_.tiles_touched += r.tiles_touched;
    for (std::uint32_t left = r.reference; left != 0; left &= left - 1) {
      const int l = __builtin_ctz(left);
      // Perspective clip coordinates are the caller's, exact: no coverage slack.
      draw_triangle(v + 3 * l, v + 3 * l, none, 0.0);
    }
  });
}

}  // namespace cullkit
