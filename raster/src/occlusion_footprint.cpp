// Occludee test on a box's exact footprint: OcclusionBuffer::parallelepiped_visible(). A box's
// projection is the convex hull of its eight projected corners, often far smaller than its
// bounding rectangle (a thin slab seen at an angle, a rotated box); testing only the pixels the
// hull touches proves more boxes hidden at no risk.
#include <cullkit/raster/occlusion_buffer.hpp>

#include "occlusion_row_span.hpp"
#include "occlusion_setup_math.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace cullkit {
using detail::floor_clamped;
using detail::span_slack;

bool OcclusionBuffer::parallelepiped_visible(const glm::mat4& clip_from_world,
                                             const Parallelepiped& box) const noexcept {
  // Orthographic frames keep their rectangle tests only (the footprint needs w as depth).
  if (mode_ != OcclusionProjection::perspective || width_ <= 0 || height_ <= 0) return true;
  const glm::dmat4 m(clip_from_world);
  const glm::dvec4 c = m * glm::dvec4(box.centre, 1.0);
  const glm::dvec4 e[3] = {m * glm::dvec4(box.half_edges[0], 0.0), m * glm::dvec4(box.half_edges[1], 0.0),
                           m * glm::dvec4(box.half_edges[2], 0.0)};
  // Corner i = centre + sum_k (bit k of i ? +1 : -1) e_k, in clip space, then on screen.
  std::array<double, 8> sx{}, sy{};
  double nearest = std::numeric_limits<double>::infinity();
  double xmin = nearest, ymin = nearest, xmax = -nearest, ymax = -nearest;
  const double half_w = 0.5 * width_, half_h = 0.5 * height_;
  for (int i = 0; i < 8; ++i) {
    glm::dvec4 p = c;
    for (int k = 0; k < 3; ++k) p += ((i >> k) & 1) != 0 ? e[k] : -e[k];
    // Not beyond the near plane (NaN included): never hidden.
    if (!(p.w > static_cast<double>(near_))) return true;
    nearest = std::min(nearest, p.w);
    sx[static_cast<std::size_t>(i)] = (p.x / p.w + 1.0) * half_w;
    sy[static_cast<std::size_t>(i)] = (1.0 - p.y / p.w) * half_h;
    xmin = std::min(xmin, sx[static_cast<std::size_t>(i)]),
    xmax = std::max(xmax, sx[static_cast<std::size_t>(i)]);
    ymin = std::min(ymin, sy[static_cast<std::size_t>(i)]),
    ymax = std::max(ymax, sy[static_cast<std::size_t>(i)]);
  }
  if (!std::isfinite(xmin + xmax + ymin + ymax)) return true;
  if (!(xmax >= 0.0 && ymax >= 0.0 && xmin < width_ && ymin < height_)) return false;  // off screen
  // The nearest corner, rounded down to float (never farther).
  const float near_f = detail::float_at_most(nearest);
  const OcclusionRect rect{std::max(floor_clamped(xmin - span_slack, 0, width_ - 1), 0),
                           std::max(floor_clamped(ymin - span_slack, 0, height_ - 1), 0),
                           std::min(floor_clamped(xmax + span_slack, 0, width_ - 1), width_ - 1),
                           std::min(floor_clamped(ymax + span_slack, 0, height_ - 1), height_ - 1)};
  // The pixels of row y the projection touches: the x range of the box's twelve projected edges
  // clipped to the band [y, y + 1]. The hull's boundary lies on those edges and every edge lies in
  // the hull, so that range is the hull's own. False when the projection misses the row.
  const auto row_span = [&](int y, OcclusionRect& row) {
    const double b0 = y - span_slack, b1 = y + 1 + span_slack;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (int i = 0; i < 8; ++i) {
      for (int k = 0; k < 3; ++k) {
        const int j = i | (1 << k);
        if (j == i) continue;
        detail::add_segment_in_band(sx[static_cast<std::size_t>(i)], sy[static_cast<std::size_t>(i)],
                                    sx[static_cast<std::size_t>(j)], sy[static_cast<std::size_t>(j)], b0, b1,
                                    lo, hi);
      }
    }
    if (!(lo <= hi)) return false;
    row = OcclusionRect{std::max(floor_clamped(lo - span_slack, 0, width_ - 1), rect.x0), y,
                        std::min(floor_clamped(hi + span_slack, 0, width_ - 1), rect.x1), y};
    return row.x0 <= row.x1;
  };
  // Quick answers first. The pixel under the projected centre lies in the footprint (the centre
  // is inside the box): open there, the box is visible. Then the whole rectangle: hidden at tile
  // level, or a first open pixel, which for a visible box often lies in its footprint too.
  if (c.w > 0.0) {
    const double cx = (c.x / c.w + 1.0) * half_w, cy = (1.0 - c.y / c.w) * half_h;
    if (cx >= 0.0 && cy >= 0.0 && cx < width_ && cy < height_) {
      const int px = static_cast<int>(cx), py = static_cast<int>(cy);
      if (rect_visible(OcclusionRect{px, py, px, py}, near_f)) return true;
    }
  }
  int open_x = 0, open_y = 0;
  if (!find_visible_pixel(rect, near_f, open_x, open_y)) return false;
  OcclusionRect row;
  if (row_span(open_y, row) && open_x >= row.x0 && open_x <= row.x1) return true;
  for (int y = rect.y0; y <= rect.y1; ++y) {
    if (row_span(y, row) && rect_visible(row, near_f)) return true;
  }
  return false;
}

}  // namespace cullkit
