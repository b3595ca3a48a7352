// Fixed-point triangle setup and the scalar reference depth kernel (see triangle_setup.hpp).
#include "triangle_setup.hpp"

#include <algorithm>

namespace cullkit::detail {

bool setup_depth_triangle(const FixedVertex& v0, const FixedVertex& v1, const FixedVertex& v2, int width,
                          int height, DepthTri& t) noexcept {
  constexpr std::int64_t one = 1 << subpixel_bits;
  constexpr std::int64_t half = one / 2;
  const FixedVertex* v[3] = {&v0, &v1, &v2};
  const std::int64_t min_x = std::min({v0.x, v1.x, v2.x});
  const std::int64_t max_x = std::max({v0.x, v1.x, v2.x});
  const std::int64_t min_y = std::min({v0.y, v1.y, v2.y});
  const std::int64_t max_y = std::max({v0.y, v1.y, v2.y});
  // Pixels whose centre (p * 256 + 128) can lie in the box.
  const std::int64_t px0 = std::max<std::int64_t>(0, -floor_div(-(min_x - half), one));
  const std::int64_t py0 = std::max<std::int64_t>(0, -floor_div(-(min_y - half), one));
  const std::int64_t px1 = std::min<std::int64_t>(width - 1, floor_div(max_x - half, one));
  const std::int64_t py1 = std::min<std::int64_t>(height - 1, floor_div(max_y - half, one));
  if (px0 > px1 || py0 > py1) return false;
  t.x0 = std::int32_t(px0), t.y0 = std::int32_t(py0), t.x1 = std::int32_t(px1), t.y1 = std::int32_t(py1);
  const std::int64_t cx = px0 * one + half;
  const std::int64_t cy = py0 * one + half;
  for (int e = 0; e < 3; ++e) {
    const FixedVertex& p = *v[e];
    const FixedVertex& q = *v[(e + 1) % 3];
    const std::int64_t a = p.y - q.y;
    const std::int64_t b = q.x - p.x;
    const bool top_left = a > 0 || (a == 0 && b > 0);
    // E(P) = a (Px - p.x) + b (Py - p.y), the cross product of (q - p) and (P - p).
    const std::int64_t e_centre = a * (cx - p.x) + b * (cy - p.y) - (top_left ? 0 : 1);
    t.a[e] = std::int32_t(a);
    t.b[e] = std::int32_t(b);
    t.s0[e] = floor_div(e_centre, one);
  }
  // Depth plane through the snapped vertices, in double, relative to the centre of (px0, py0).
  const double x0 = double(v0.x) / one, y0 = double(v0.y) / one;
  const double e1x = double(v1.x - v0.x) / one, e1y = double(v1.y - v0.y) / one;
  const double e2x = double(v2.x - v0.x) / one, e2y = double(v2.y - v0.y) / one;
  const double dz1 = double(v1.z) - double(v0.z), dz2 = double(v2.z) - double(v0.z);
  const double det = e1x * e2y - e1y * e2x;
  const double dzdx = (dz1 * e2y - dz2 * e1y) / det;
  const double dzdy = (dz2 * e1x - dz1 * e2x) / det;
  const double zb = double(v0.z) + dzdx * (double(px0) + 0.5 - x0) + dzdy * (double(py0) + 0.5 - y0);
  t.zb = float(zb);
  t.dzdx = float(dzdx);
  t.dzdy = float(dzdy);
  t.zmin = std::min({v0.z, v1.z, v2.z});
  t.zmax = std::max({v0.z, v1.z, v2.z});
  return true;
}

void depth_block_scalar(const DepthTri& t, int bx, int by, int cols, int rows, const std::int32_t s[3],
                        int partial_mask, float* depth, int stride, DepthCompare compare,
                        std::uint32_t* counts) noexcept {
  for (int dy = 0; dy < rows; ++dy) {
    for (int dx = 0; dx < cols; ++dx) {
      bool inside = true;
      for (int e = 0; e < 3; ++e) {
        if ((partial_mask & (1 << e)) != 0 && s[e] + t.a[e] * dx + t.b[e] * dy < 0) inside = false;
      }
      if (!inside) continue;
      const std::size_t idx = std::size_t(by + dy) * std::size_t(stride) + std::size_t(bx + dx);
      if (counts != nullptr) {
        ++counts[idx];
        continue;
      }
      const float z = plane_depth(t, bx + dx, by + dy);
      if (depth_passes(compare, z, depth[idx])) depth[idx] = z;
    }
  }
}

void depth_tile_scalar(const DepthTri& t, const PixelRect& r, float* depth, int stride, DepthCompare compare,
                       std::uint32_t* counts) {
  const int ys = std::max(r.y0, t.y0 & ~7), ye = std::min(r.y1 - 1, t.y1);
  const int xs = std::max(r.x0, t.x0 & ~7), xe = std::min(r.x1 - 1, t.x1);
  for (int by = ys; by <= ye; by += 8) {
    for (int bx = xs; bx <= xe; bx += 8) {
      std::int32_t s[3];
      int partial = 0;
      if (!classify_block(t, bx, by, s, partial)) continue;
      depth_block_scalar(t, bx, by, std::min(8, r.x1 - bx), std::min(8, r.y1 - by), s, partial, depth, stride,
                         compare, counts);
    }
  }
}

}  // namespace cullkit::detail
