#pragma once
// Line clipping (Cohen-Sutherland outcodes, Liang-Barsky parametric clipping) and Bresenham
// midpoint rasterisation (Bresenham 1965).
#include <glm/glm.hpp>

#include <cstdint>
#include <utility>
#include <vector>

namespace cullkit {

/// Cohen-Sutherland outcode bits of a point against the box [xmin, xmax] x [ymin, ymax]
/// (Cohen-Sutherland's TBRL order: top = 8, bottom = 4, right = 2, left = 1).
enum OutcodeBits : std::uint8_t { outcode_left = 1, outcode_right = 2, outcode_bottom = 4, outcode_top = 8 };

/// Outcode of p against [lo, hi] (inside or on the border = 0).
[[nodiscard]] std::uint8_t outcode(const glm::vec2& p, const glm::vec2& lo, const glm::vec2& hi) noexcept;
/// Outcode of a clip-space point against the 6 planes -w <= x, y <= w, z_min * w <= z <= w
/// (bits: 1 left, 2 right, 4 bottom, 8 top, 16 near, 32 far). z_min is -1 or 0 (camera.hpp).
[[nodiscard]] std::uint8_t clip_outcode(const glm::vec4& p, float z_min) noexcept;

/// Liang-Barsky clipping of segment p0 -> p1 against [lo, hi]: on success t0 <= t1 are the
/// parameters of the visible part (p(t) = p0 + t (p1 - p0)); false when it misses the box.
/// Cohen-Sutherland outcodes do the trivial accept/reject first.
[[nodiscard]] bool clip_line_2d(const glm::vec2& p0, const glm::vec2& p1, const glm::vec2& lo,
                                const glm::vec2& hi, float& t0, float& t1) noexcept;
/// Liang-Barsky in homogeneous clip space against the view volume (planes of clip_outcode),
/// after the outcode trivial tests. Clipping here handles segments crossing or behind the camera.
[[nodiscard]] bool clip_line_homogeneous(const glm::vec4& p0, const glm::vec4& p1, float z_min, float& t0,
                                         float& t1) noexcept;

/// Bresenham midpoint line from (x0, y0) to (x1, y1), both endpoints included, all octants, one
/// pixel per step along the major axis (8-connected). Symmetric: the pixel set is the same for the
/// reversed segment (both are walked from the endpoint with the smaller major coordinate).
/// Calls plot(x, y, i, n) for step i of n (i = 0 at that canonical start).
template <class Plot>
void bresenham_line(int x0, int y0, int x1, int y1, Plot&& plot) {
  const bool steep = (y1 > y0 ? y1 - y0 : y0 - y1) > (x1 > x0 ? x1 - x0 : x0 - x1);
  if (steep) {
    std::swap(x0, y0);
    std::swap(x1, y1);
  }
  if (x0 > x1 || (x0 == x1 && y0 > y1)) {
    std::swap(x0, x1);
    std::swap(y0, y1);
  }
  const std::int64_t dx = std::int64_t(x1) - x0;
  const std::int64_t dy = y1 >= y0 ? std::int64_t(y1) - y0 : std::int64_t(y0) - y1;
  const int ystep = y1 >= y0 ? 1 : -1;
  // Midpoint decision d = 2 F(M) with F(x, y) = dy (x - x0) - dx |y - y0| (Bresenham's midpoint form, all octants by
  // mirroring); a tie (the line passes through the midpoint) keeps the minor coordinate. Walking
  // from the canonical endpoint makes the reversed segment produce the same pixels.
  std::int64_t d = 2 * dy - dx;
  int y = y0;
  const int n = int(dx) + 1;
  for (int i = 0; i < n; ++i) {
    const int x = x0 + i;
    if (steep) {
      plot(y, x, i, n);
    } else {
      plot(x, y, i, n);
    }
    if (d > 0) {
      y += ystep;
      d -= 2 * dx;
    }
    d += 2 * dy;
  }
}

/// Pixels of bresenham_line(x0, y0, x1, y1) in walk order (convenience for tests and tools).
[[nodiscard]] std::vector<glm::ivec2> line_pixels(int x0, int y0, int x1, int y1);

}  // namespace cullkit
