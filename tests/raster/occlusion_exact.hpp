#pragma once
// Shared helpers of the occlusion-buffer tests: exact (double) ray casts against clip-space
// triangles, the conservativeness check of a drawn buffer against them, a box mesh, and random
// walls to hide things behind.
#include <cullkit/raster/camera.hpp>
#include <cullkit/raster/occlusion_buffer.hpp>

#include <gtest/gtest.h>
#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

namespace cullkit {

// View depth w of the exact hit of the ray through NDC (xn, yn) with clip triangle t, or +inf
// when it misses or hits in front of the near plane (homogeneous: sum l_k (x_k - xn w_k) = 0,
// sum l_k (y_k - yn w_k) = 0, sum l_k = 1, every l_k >= 0; barycentrics solved in double).
template <class Vec4>
inline double ray_hit_w(const Vec4* t, double xn, double yn, double near) {
  double m[3][3];
  for (int k = 0; k < 3; ++k) {
    m[0][k] = static_cast<double>(t[k].x) - xn * t[k].w;
    m[1][k] = static_cast<double>(t[k].y) - yn * t[k].w;
    m[2][k] = 1.0;
  }
  const auto det3 = [](const double a[3][3]) {
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
           a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
  };
  const double det = det3(m);
  if (!(std::fabs(det) > 1e-300) || !std::isfinite(det)) return std::numeric_limits<double>::infinity();
  double l[3];
  for (int c = 0; c < 3; ++c) {
    double a[3][3];
    std::memcpy(a, m, sizeof(a));
    for (int r = 0; r < 3; ++r) a[r][c] = r == 2 ? 1.0 : 0.0;
    l[c] = det3(a) / det;
  }
  if (!(l[0] >= 0 && l[1] >= 0 && l[2] >= 0)) return std::numeric_limits<double>::infinity();
  const double w = l[0] * t[0].w + l[1] * t[1].w + l[2] * t[2].w;
  return w >= near ? w : std::numeric_limits<double>::infinity();
}

// The occlusion tests' camera: 60 degrees, aspect 1.5, near 0.5, at the origin looking down -z.
inline glm::mat4 test_view_projection() {
  return perspective_matrix(glm::radians(60.0f), 1.5f, 0.5f, 100.0f, DepthConvention::standard) *
         look_at_matrix(glm::vec3(0, 0, 0), glm::vec3(0, 0, -1), glm::vec3(0, 1, 0));
}

// Checks every covered pixel at a 5 x 5 grid of points (corners included): the nearest exact hit
// must exist and lie no farther than the stored depth. Returns the number of covered pixels.
// Triangles wholly beyond the near plane are skipped for samples outside their screen box.
template <class Vec4>
inline int expect_conservative(const OcclusionBuffer& buf, const std::vector<Vec4>& tris, double near) {
  const int W = buf.width(), H = buf.height();
  struct Box {
    double x0, y0, x1, y1;
  };
  std::vector<Box> boxes;
  for (std::size_t t = 0; t < tris.size(); t += 3) {
    Box b{-1e300, -1e300, 1e300, 1e300};
    if (tris[t].w > near && tris[t + 1].w > near && tris[t + 2].w > near) {
      b = {1e300, 1e300, -1e300, -1e300};
      for (int k = 0; k < 3; ++k) {
        const Vec4& c = tris[t + static_cast<std::size_t>(k)];
        const double xn = static_cast<double>(c.x) / c.w, yn = static_cast<double>(c.y) / c.w;
        b.x0 = std::min(b.x0, xn), b.x1 = std::max(b.x1, xn), b.y0 = std::min(b.y0, yn),
        b.y1 = std::max(b.y1, yn);
      }
      b.x0 -= 1e-6, b.y0 -= 1e-6, b.x1 += 1e-6, b.y1 += 1e-6;
    }
    boxes.push_back(b);
  }
  int covered = 0;
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const float d = buf.depth_at(x, y);
      if (d == std::numeric_limits<float>::infinity()) continue;
      ++covered;
      for (int sy = 0; sy <= 4; ++sy) {
        for (int sx = 0; sx <= 4; ++sx) {
          const double px = x + sx / 4.0, py = y + sy / 4.0;
          const double xn = px / W * 2.0 - 1.0, yn = 1.0 - py / H * 2.0;
          double best = std::numeric_limits<double>::infinity();
          for (std::size_t t = 0; t < tris.size(); t += 3) {
            const Box& b = boxes[t / 3];
            if (xn < b.x0 || xn > b.x1 || yn < b.y0 || yn > b.y1) continue;
            best = std::min(best, ray_hit_w(&tris[t], xn, yn, near));
          }
          if (!(best <= static_cast<double>(d) * (1.0 + 1e-7))) {
            ADD_FAILURE() << "pixel " << x << "," << y << " sample " << sx << "," << sy << " stored " << d
                          << " nearest hit " << best;
            return covered;
          }
        }
      }
    }
  }
  return covered;
}

// A box's 12 triangles (outward, counter-clockwise) and its 8 corners.
inline void box_mesh(const glm::vec3& lo, const glm::vec3& hi, std::vector<glm::vec3>& p,
                     std::vector<std::uint32_t>& idx) {
  const auto base = static_cast<std::uint32_t>(p.size());
  for (int i = 0; i < 8; ++i) p.emplace_back(i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z);
  const std::uint32_t f[12][3] = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                                  {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  for (const auto& t : f) {
    for (std::uint32_t k : t) idx.push_back(base + k);
  }
}

// The world point p (projected in double by vp) is behind the stored depth of its pixel, or off
// the buffer: the check that a proven-hidden shape is hidden at each of its samples.
inline void expect_behind_buffer(const OcclusionBuffer& buf, const glm::dmat4& vp, const glm::dvec3& p) {
  const int width = buf.width(), height = buf.height();
  const glm::dvec4 c = vp * glm::dvec4(p, 1.0);
  ASSERT_GT(c.w, 0.0);
  const double sx = (c.x / c.w + 1.0) * 0.5 * width, sy = (1.0 - c.y / c.w) * 0.5 * height;
  const int px = static_cast<int>(std::floor(sx)), py = static_cast<int>(std::floor(sy));
  if (px < 0 || py < 0 || px >= width || py >= height) return;
  ASSERT_LT(static_cast<double>(buf.depth_at(px, py)), c.w)
      << "sample (" << sx << ", " << sy << ") at depth " << c.w << " is not behind the buffer";
}

// Six thin walls (boxes 0.4 deep, 2 to 6 wide and high) 3.5 to 5.5 in front of
// test_view_projection()'s eye, looking down -z, drawn as one occluder with its adjacency.
inline void draw_random_walls(OcclusionBuffer& buf, const glm::mat4& vp, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<glm::vec3> p;
  std::vector<std::uint32_t> idx;
  for (int k = 0; k < 6; ++k) {
    const glm::vec3 c(u(rng) * 4.0f, u(rng) * 3.0f, -4.5f + u(rng));
    const glm::vec3 e(1.0f + std::fabs(u(rng)) * 2.0f, 1.0f + std::fabs(u(rng)) * 2.0f, 0.2f);
    box_mesh(c - e, c + e, p, idx);
  }
  std::vector<std::uint32_t> opp(idx.size());
  ASSERT_TRUE(build_opposite_vertices(idx, opp));
  ASSERT_EQ(buf.draw(vp, p, idx, opp), RasterStatus::ok);
}

}  // namespace cullkit
