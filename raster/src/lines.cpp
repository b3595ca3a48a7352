// Cohen-Sutherland outcodes, Liang-Barsky clipping (2D and homogeneous) and line pixel lists.
#include <cullkit/raster/lines.hpp>

namespace cullkit {

std::uint8_t outcode(const glm::vec2& p, const glm::vec2& lo, const glm::vec2& hi) noexcept {
  std::uint8_t c = 0;
  if (p.x < lo.x) c |= outcode_left;
  if (p.x > hi.x) c |= outcode_right;
  if (p.y < lo.y) c |= outcode_bottom;
  if (p.y > hi.y) c |= outcode_top;
  return c;
}

std::uint8_t clip_outcode(const glm::vec4& p, float z_min) noexcept {
  std::uint8_t c = 0;
  if (p.x < -p.w) c |= 1;
  if (p.x > p.w) c |= 2;
  if (p.y < -p.w) c |= 4;
  if (p.y > p.w) c |= 8;
  if (p.z < z_min * p.w) c |= 16;
  if (p.z > p.w) c |= 32;
  return c;
}

namespace {
// One Liang-Barsky boundary: the segment is inside where q + p t >= 0 (p = derivative).
bool clip_boundary(float q, float p, float& t0, float& t1) noexcept {
  if (p == 0.0f) return q >= 0.0f;  // parallel: inside or outside entirely
  const float t = -q / p;
  if (p > 0.0f) {  // entering
    if (t > t1) return false;
    if (t > t0) t0 = t;
  } else {  // leaving
    if (t < t0) return false;
    if (t < t1) t1 = t;
  }
  return true;
}
}  // namespace

bool clip_line_2d(const glm::vec2& p0, const glm::vec2& p1, const glm::vec2& lo, const glm::vec2& hi,
                  float& t0, float& t1) noexcept {
  t0 = 0.0f;
  t1 = 1.0f;
  const std::uint8_t c0 = outcode(p0, lo, hi), c1 = outcode(p1, lo, hi);
  if ((c0 & c1) != 0) return false;  // trivially rejected
  if ((c0 | c1) == 0) return true;   // trivially accepted
  const glm::vec2 d = p1 - p0;
  return clip_boundary(p0.x - lo.x, d.x, t0, t1) && clip_boundary(hi.x - p0.x, -d.x, t0, t1) &&
         clip_boundary(p0.y - lo.y, d.y, t0, t1) && clip_boundary(hi.y - p0.y, -d.y, t0, t1) && t0 <= t1;
}

bool clip_line_homogeneous(const glm::vec4& p0, const glm::vec4& p1, float z_min, float& t0,
                           float& t1) noexcept {
  t0 = 0.0f;
  t1 = 1.0f;
  const std::uint8_t c0 = clip_outcode(p0, z_min), c1 = clip_outcode(p1, z_min);
  if ((c0 & c1) != 0) return false;
  if ((c0 | c1) == 0) return true;
  const glm::vec4 d = p1 - p0;
  // Signed distances to the six planes are affine in t: q + p t.
  return clip_boundary(p0.w + p0.x, d.w + d.x, t0, t1) && clip_boundary(p0.w - p0.x, d.w - d.x, t0, t1) &&
         clip_boundary(p0.w + p0.y, d.w + d.y, t0, t1) && clip_boundary(p0.w - p0.y, d.w - d.y, t0, t1) &&
         clip_boundary(p0.z - z_min * p0.w, d.z - z_min * d.w, t0, t1) &&
         clip_boundary(p0.w - p0.z, d.w - d.z, t0, t1) && t0 <= t1;
}

std::vector<glm::ivec2> line_pixels(int x0, int y0, int x1, int y1) {
  std::vector<glm::ivec2> out;
  bresenham_line(x0, y0, x1, y1, [&](int x, int y, int, int) { out.emplace_back(x, y); });
  return out;
}

}  // namespace cullkit
