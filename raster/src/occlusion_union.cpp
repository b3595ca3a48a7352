// Union coverage of one occluder draw (contract in occlusion_buffer.hpp): pixels wholly inside
// the union of a dense mesh's triangles, though no single triangle (with its edge neighbours)
// contains them. Three passes over the draw's triangles of the dominant screen orientation F:
//  1. every referenced vertex checked (finite, beyond the near plane), the orientation chosen;
//  2. per F triangle: its 1/(farthest vertex depth) into the pixels its screen box overlaps; its
//     contour edges' crossings of the pixel-centre rows into per-row winding deltas (the
//     coverage count of F at each centre is the prefix sum of all F edges' crossings: F
//     triangles share one orientation, so none cancels another, while the two crossings of an
//     interior edge cancel each other and are skipped); its contour edges' pixels flagged;
//  3. per pixel of the draw's box: clean and counted at least once -> the pixel's bound.
// Exactness: crossings are computed from each edge's endpoints in a canonical order (lower row
// first), so an edge shared by two F triangles crosses at the same place for both, and the
// half-open row rule counts a shared vertex once. Rounding can only move a crossing by far less
// than the contour margin: a clean pixel's centre lies more than half a pixel from every contour
// edge, so its count is exact wherever it matters.
#include "occlusion_setup_math.hpp"

#include <cullkit/raster/occlusion_buffer.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cullkit {
namespace {

constexpr int tile_size = OcclusionBuffer::tile_size;
constexpr std::size_t tile_pixels = static_cast<std::size_t>(tile_size * tile_size);

// Union coverage pays where the per-triangle rule cannot cover pixels: meshes of at least this
// many F triangles averaging at most this many square pixels each (automatic mode).
constexpr std::size_t union_min_triangles = 16;
constexpr double union_max_mean_area = 16.0;

// floor and ceil of x clamped to [-2, limit + 2] (limit: a buffer side), so that the results fit
// an int; by truncation, which the x86-64 baseline does in two instructions (std::floor needs
// SSE4.1 to be as cheap).
inline int floor_in(double x, double limit) noexcept {
  x = std::clamp(x, -2.0, limit + 2.0);
  int t = static_cast<int>(x + 4.0) - 4;
  if (static_cast<double>(t) > x) --t;
  return t;
}
inline int ceil_in(double x, double limit) noexcept {
  const int t = floor_in(x, limit);
  return static_cast<double>(t) < std::clamp(x, -2.0, limit + 2.0) ? t + 1 : t;
}

struct Screen {
  double x, y;
};

// Twice the signed screen area of (a, b, c).
inline double orient(const Screen& a, const Screen& b, const Screen& c) noexcept {
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

}  // namespace

bool OcclusionBuffer::draw_union(std::span<const glm::vec3> positions, std::span<const std::uint32_t> indices,
                                 std::span<const std::uint32_t> opposite, bool forced) {
  // Too few triangles for the automatic rule (a box's 12): decided before any vertex is touched.
  if (!forced && indices.size() / 3 < union_min_triangles) return false;
  const std::size_t n = positions.size();
  const double W = width_, H = height_;
  const double near = static_cast<double>(near_) * (1.0 + 1e-6);
  // Screen positions, once per vertex (the stamp says which are this draw's; draw() sized the
  // scratch with reserve_vertices).
  glm::dvec2* const screen_of = union_screen_.data();
  const auto screen = [&](std::uint32_t i) -> Screen { return {screen_of[i].x, screen_of[i].y}; };
  // Pass 1: validity, each triangle's orientation (0 counter-clockwise on screen, 1 clockwise or
  // degenerate), the dominant one and its screen box.
  const std::size_t triangles = indices.size() / 3;
  reserve_triangles(triangles);
  double area[2] = {0.0, 0.0};
  std::size_t count[2] = {0, 0};
  double box[2][4] = {{W, H, 0.0, 0.0}, {W, H, 0.0, 0.0}};  // xmin, ymin, xmax, ymax per side
  double magnitude = 0.0;
  for (std::size_t t = 0; t < triangles; ++t) {
    Screen s[3];
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t i = indices[3 * t + static_cast<std::size_t>(k)];
      if (i >= n) return false;
      if (union_screen_stamp_[i] != draw_stamp_) {
        const glm::vec4& c = transformed(positions, i);
        if (!(c.w >= near) || !std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.w)) return false;
        const double inv_w = 1.0 / static_cast<double>(c.w);
        screen_of[i] = {(static_cast<double>(c.x) * inv_w + 1.0) * 0.5 * W,
                        (1.0 - static_cast<double>(c.y) * inv_w) * 0.5 * H};
        union_screen_stamp_[i] = draw_stamp_;
        magnitude = std::max({magnitude, std::fabs(screen_of[i].x), std::fabs(screen_of[i].y)});
      }
      s[k] = screen(i);
    }
    const double a = orient(s[0], s[1], s[2]);
    const int side = a > 0.0 ? 0 : 1;
    union_side_[t] = static_cast<std::uint8_t>(a == 0.0 ? 2 : side);
    area[side] += std::fabs(a) * 0.5;
    count[side] += a != 0.0 ? 1 : 0;
    double* b = box[side];
    b[0] = std::min({b[0], s[0].x, s[1].x, s[2].x}), b[1] = std::min({b[1], s[0].y, s[1].y, s[2].y});
    b[2] = std::max({b[2], s[0].x, s[1].x, s[2].x}), b[3] = std::max({b[3], s[0].y, s[1].y, s[2].y});
  }
  const int side = area[0] >= area[1] ? 0 : 1;
  if (count[side] == 0) return false;
  if (!forced && (count[side] < union_min_triangles ||
                  area[side] > union_max_mean_area * static_cast<double>(count[side]))) {
    return false;
  }
  // The draw's box: pixels any F triangle can touch (a pixel of margin), clamped to the buffer.
  const double xmin = box[side][0], ymin = box[side][1], xmax = box[side][2], ymax = box[side][3];
  const int rx0 = std::max(0, floor_in(xmin, W) - 1);
  const int ry0 = std::max(0, floor_in(ymin, H) - 1);
  const int rx1 = std::min(width_ - 1, floor_in(xmax, W) + 1);
  const int ry1 = std::min(height_ - 1, floor_in(ymax, H) + 1);
  if (rx0 > rx1 || ry0 > ry1) return false;
  const std::size_t stride = static_cast<std::size_t>(width_) + 1;
  for (int y = ry0; y <= ry1; ++y) {
    const std::size_t row = static_cast<std::size_t>(y);
    std::fill_n(union_winding_.data() + row * stride + static_cast<std::size_t>(rx0), rx1 - rx0 + 1, 0);
    std::fill_n(union_dirty_.data() + row * static_cast<std::size_t>(width_) + static_cast<std::size_t>(rx0),
                rx1 - rx0 + 1, std::uint8_t{0});
  }
  for (int y = ry0; y <= ry1; ++y) {
    std::fill_n(union_bound_.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) +
                    static_cast<std::size_t>(rx0),
                rx1 - rx0 + 1, std::numeric_limits<float>::infinity());
  }
  // Contour margin in pixels: far above the rounding of double screen coordinates, and of the
  // drawn clip coordinates' own error (8 x 2^-24 of each, so a vertex sits within 1e-6 of its
  // distance from the buffer's centre, in pixels, of its exact place).
  const double margin = 1.0 / 64.0 + 1e-6 * (magnitude + W + H);
  const auto mark_contour = [&](const Screen& p, const Screen& q) {
    const double lo_y = std::min(p.y, q.y), hi_y = std::max(p.y, q.y);
    const int y0 = std::max(ry0, floor_in(lo_y - margin, H));
    const int y1 = std::min(ry1, floor_in(hi_y + margin, H));
    const double dy = q.y - p.y;
    for (int y = y0; y <= y1; ++y) {
      // The segment's x range over the row band [y, y + 1], widened by the margin.
      double xa, xb;
      if (std::fabs(dy) <= 1e-300) {
        xa = std::min(p.x, q.x), xb = std::max(p.x, q.x);
      } else {
        const double ya = std::clamp(static_cast<double>(y) - margin, lo_y, hi_y);
        const double yb = std::clamp(static_cast<double>(y) + 1.0 + margin, lo_y, hi_y);
        const double sa = p.x + (ya - p.y) * (q.x - p.x) / dy, sb = p.x + (yb - p.y) * (q.x - p.x) / dy;
        xa = std::min(sa, sb), xb = std::max(sa, sb);
      }
      const int c0 = std::max(rx0, floor_in(xa - margin, W));
      const int c1 = std::min(rx1, floor_in(xb + margin, W));
      if (c0 > c1) continue;
      std::fill_n(union_dirty_.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) +
                      static_cast<std::size_t>(c0),
                  c1 - c0 + 1, std::uint8_t{1});
    }
  };
  const auto add_crossings = [&](const Screen& p, const Screen& q) {
    if (p.y == q.y) return;
    // Canonical order, lower row first, so a shared edge crosses identically for both sides.
    const bool down = q.y > p.y;
    const Screen& a = down ? p : q;
    const Screen& b = down ? q : p;
    const std::int32_t delta = down ? 1 : -1;
    // Rows whose centre y + 0.5 lies in [a.y, b.y).
    const int y0 = std::max(ry0, ceil_in(a.y - 0.5, H));
    const int y1 = std::min(ry1, ceil_in(b.y - 0.5, H) - 1);
    const double slope = (b.x - a.x) / (b.y - a.y);
    for (int y = y0; y <= y1; ++y) {
      const double x = a.x + (static_cast<double>(y) + 0.5 - a.y) * slope;
      // The first column whose centre lies at or right of the crossing.
      const int first = ceil_in(x - 0.5, W);
      if (first > rx1) continue;
      const int column = std::max(first, rx0);
      union_winding_[static_cast<std::size_t>(y) * stride + static_cast<std::size_t>(column)] += delta;
    }
  };
  // Pass 2.
  for (std::size_t t = 0; t < indices.size(); t += 3) {
    if (union_side_[t / 3] != side) continue;
    const std::uint32_t vi[3] = {indices[t], indices[t + 1], indices[t + 2]};
    const Screen s[3] = {screen(vi[0]), screen(vi[1]), screen(vi[2])};
    // Depth: 1 / farthest vertex depth, rounded down to float, into every pixel the triangle's
    // screen box overlaps (widened by the margin): any triangle overlapping a pixel is among them.
    const double far_w = std::max({static_cast<double>(clip_[vi[0]].w), static_cast<double>(clip_[vi[1]].w),
                                   static_cast<double>(clip_[vi[2]].w)});
    const double bound = 1.0 / far_w;
    const float bound_f = detail::float_at_most(bound);
    const double bxmin = std::min({s[0].x, s[1].x, s[2].x}), bxmax = std::max({s[0].x, s[1].x, s[2].x});
    const double bymin = std::min({s[0].y, s[1].y, s[2].y}), bymax = std::max({s[0].y, s[1].y, s[2].y});
    const int bx0 = std::max(rx0, floor_in(bxmin - margin, W));
    const int by0 = std::max(ry0, floor_in(bymin - margin, H));
    const int bx1 = std::min(rx1, floor_in(bxmax + margin, W));
    const int by1 = std::min(ry1, floor_in(bymax + margin, H));
    for (int y = by0; y <= by1; ++y) {
      float* row = union_bound_.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(width_);
      for (int x = bx0; x <= bx1; ++x) row[x] = std::min(row[x], bound_f);
    }
    for (int e = 0; e < 3; ++e) {
      const Screen& p = s[e];
      const Screen& q = s[(e + 1) % 3];
      const std::uint32_t k = opposite[t + static_cast<std::size_t>(e)];
      if ((k & opposite_inconsistent) == 0 && k < n && union_screen_stamp_[k] == draw_stamp_) {
        // An interior edge: the neighbour (drawn, so checked in pass 1) lies strictly on the
        // other side and, consistently oriented, is an F triangle traversing the edge the other
        // way, so their two crossings cancel exactly (computed alike): both are skipped.
        const Screen o = screen(k);
        const double other = orient(p, q, o);
        // Far above the rounding of any orientation of these three points (the differences of
        // coordinates up to `magnitude` carry an absolute error of a few ulp of it), so the
        // neighbour's own orientation in pass 1 has the same sign.
        const double pq = std::fabs(q.x - p.x) + std::fabs(q.y - p.y);
        const double po = std::fabs(o.x - p.x) + std::fabs(o.y - p.y);
        const double tolerance = 1e-9 * pq * po + 1e-14 * magnitude * (pq + po);
        if (side == 0 ? other < -tolerance : other > tolerance) continue;
      }
      add_crossings(p, q);
      mark_contour(p, q);
    }
  }
  // Pass 3: clean pixels covered at least once get their own bound (in tiles written empty
  // first if this frame has not touched them yet).
  const int tx0 = rx0 / tile_size, tx1 = rx1 / tile_size, ty0 = ry0 / tile_size, ty1 = ry1 / tile_size;
  for (int ty = ty0; ty <= ty1; ++ty) {
    for (int tx = tx0; tx <= tx1; ++tx) {
      touch_tile(static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles_x_) +
                 static_cast<std::size_t>(tx));
    }
  }
  std::uint64_t covered = 0;
  for (int y = ry0; y <= ry1; ++y) {
    const std::int32_t* winding = union_winding_.data() + static_cast<std::size_t>(y) * stride;
    const std::uint8_t* dirty =
        union_dirty_.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(width_);
    const float* bound = union_bound_.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(width_);
    std::int32_t sum = 0;
    for (int x = rx0; x <= rx1; ++x) {
      sum += winding[x];
      if (sum == 0 || dirty[x] != 0) continue;
      const std::size_t tile = static_cast<std::size_t>(y / tile_size) * static_cast<std::size_t>(tiles_x_) +
                               static_cast<std::size_t>(x / tile_size);
      float& pixel = inverse_depth_[tile * tile_pixels +
                                    static_cast<std::size_t>((y % tile_size) * tile_size + x % tile_size)];
      pixel = std::max(pixel, bound[x]);
      ++covered;
    }
  }
  // Tile minima of the box's tiles.
  for (int ty = ty0; ty <= ty1; ++ty) {
    for (int tx = tx0; tx <= tx1; ++tx) {
      const std::size_t tile =
          static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles_x_) + static_cast<std::size_t>(tx);
      const float* p = inverse_depth_.data() + tile * tile_pixels;
      tile_min_[tile] = *std::min_element(p, p + tile_pixels);
    }
  }
  ++stats_.union_draws;
  stats_.union_pixels += covered;
  return true;
}

}  // namespace cullkit
