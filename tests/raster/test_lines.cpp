// Bresenham lines and line clipping: exact pixel sets, endpoints, symmetry, octants, clipping.
#include <cullkit/raster/lines.hpp>
#include <cullkit/raster/renderer.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

namespace cullkit {
namespace {

std::set<std::pair<int, int>> as_set(const std::vector<glm::ivec2>& v) {
  std::set<std::pair<int, int>> s;
  for (const auto& p : v) s.emplace(p.x, p.y);
  return s;
}

TEST(Bresenham, KnownPixelSets) {
  using P = std::vector<glm::ivec2>;
  EXPECT_EQ(line_pixels(0, 0, 5, 2), (P{{0, 0}, {1, 0}, {2, 1}, {3, 1}, {4, 2}, {5, 2}}));
  EXPECT_EQ(line_pixels(0, 0, 3, 0), (P{{0, 0}, {1, 0}, {2, 0}, {3, 0}}));
  EXPECT_EQ(line_pixels(2, 5, 2, 2), (P{{2, 2}, {2, 3}, {2, 4}, {2, 5}}));
  EXPECT_EQ(line_pixels(0, 0, 3, -3), (P{{0, 0}, {1, -1}, {2, -2}, {3, -3}}));
  EXPECT_EQ(line_pixels(4, 4, 4, 4), (P{{4, 4}}));
  // Steep, negative direction: (1, 0) to (0, 4); at y = 2 the line passes through the midpoint
  // x = 0.5 and the tie keeps the minor coordinate of the walk start (0, 4 -> 1, 0 the same).
  EXPECT_EQ(as_set(line_pixels(1, 0, 0, 4)), as_set(P{{1, 0}, {1, 1}, {1, 2}, {0, 3}, {0, 4}}));
}

TEST(Bresenham, AllOctantsEndpointsConnectivityAndSymmetry) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> c(-40, 40);
  for (int i = 0; i < 2000; ++i) {
    const int x0 = c(rng), y0 = c(rng), x1 = c(rng), y1 = c(rng);
    const auto px = line_pixels(x0, y0, x1, y1);
    ASSERT_EQ(int(px.size()), std::max(std::abs(x1 - x0), std::abs(y1 - y0)) + 1);
    const auto s = as_set(px);
    ASSERT_TRUE(s.count({x0, y0}) && s.count({x1, y1}));
    for (std::size_t k = 1; k < px.size(); ++k) {  // 8-connected, one step along the major axis
      ASSERT_LE(std::abs(px[k].x - px[k - 1].x), 1);
      ASSERT_LE(std::abs(px[k].y - px[k - 1].y), 1);
    }
    ASSERT_EQ(s, as_set(line_pixels(x1, y1, x0, y0)));
    // Every pixel is within half a pixel of the ideal line along the minor axis.
    const double dx = x1 - x0, dy = y1 - y0;
    for (const auto& p : px) {
      if (std::abs(dx) >= std::abs(dy) && dx != 0) {
        ASSERT_LE(std::abs(y0 + dy * (p.x - x0) / dx - p.y), 0.5 + 1e-9);
      } else if (dy != 0) {
        ASSERT_LE(std::abs(x0 + dx * (p.y - y0) / dy - p.x), 0.5 + 1e-9);
      }
    }
  }
}

TEST(LineClip, OutcodesAndLiangBarsky) {
  const glm::vec2 lo(0, 0), hi(10, 10);
  EXPECT_EQ(outcode({-1, 5}, lo, hi), outcode_left);
  EXPECT_EQ(outcode({11, 11}, lo, hi), outcode_right | outcode_top);
  EXPECT_EQ(outcode({5, -2}, lo, hi), outcode_bottom);
  float t0, t1;
  EXPECT_TRUE(clip_line_2d({1, 1}, {9, 9}, lo, hi, t0, t1));
  EXPECT_EQ(t0, 0.0f);
  EXPECT_EQ(t1, 1.0f);
  EXPECT_FALSE(clip_line_2d({-5, -1}, {-1, 20}, lo, hi, t0, t1));  // trivially rejected (left)
  EXPECT_FALSE(clip_line_2d({-5, 8}, {2, 15}, lo, hi, t0, t1));    // misses the corner
  ASSERT_TRUE(clip_line_2d({-10, 5}, {20, 5}, lo, hi, t0, t1));
  EXPECT_NEAR(t0, 1.0f / 3.0f, 1e-6f);
  EXPECT_NEAR(t1, 2.0f / 3.0f, 1e-6f);
  ASSERT_TRUE(clip_line_2d({5, -5}, {5, 5}, lo, hi, t0, t1));
  EXPECT_NEAR(t0, 0.5f, 1e-6f);
  EXPECT_EQ(t1, 1.0f);
}

TEST(LineClip, HomogeneousClipsAtTheNearPlane) {
  // From behind the camera (w < 0) to in front: the visible part starts on the near plane.
  const glm::vec4 a(0, 0, -3, -1), b(0, 0, 3, 5);  // standard depth: near plane z = -w
  float t0, t1;
  ASSERT_TRUE(clip_line_homogeneous(a, b, -1.0f, t0, t1));
  const glm::vec4 p = a + t0 * (b - a);
  EXPECT_NEAR(p.z, -p.w, 1e-5f);
  EXPECT_GT(p.w, 0.0f);
  EXPECT_NEAR(t1, 1.0f, 1e-6f);
  EXPECT_EQ(clip_outcode(a, -1.0f) & 16, 16);
  // Entirely behind: rejected.
  EXPECT_FALSE(clip_line_homogeneous({0, 0, -3, -1}, {1, 0, -4, -2}, -1.0f, t0, t1));
}

TEST(Lines, RendererDrawsClippedLinesWithDepthTest) {
  Framebuffer fb(64, 64);
  fb.clear_color({0, 0, 0, 1});
  fb.clear_depth(1.0f);
  Camera cam = Camera::look_at({0, 0, 5}, {0, 0, 0}, {0, 1, 0});
  cam.set_perspective(0.8f, 1.0f, 0.1f, 100.0f);
  Renderer r;
  ASSERT_EQ(r.begin(fb, cam, {}), RasterStatus::ok);
  // A quad at z = 0 hides the line segment behind it (z = -1) but not the one in front (z = 1).
  const std::vector<glm::vec3> quad = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0},
                                       {-1, -1, 0}, {1, 1, 0},  {-1, 1, 0}};
  DrawOptions o;
  o.shading = ShadingModel::unlit;
  o.color_override = glm::vec4(0, 0, 1, 1);
  ASSERT_EQ(r.draw({quad, {}, {}}, o), RasterStatus::ok);
  LineOptions red;
  red.color = {1, 0, 0, 1};
  ASSERT_EQ(r.draw_line({-3, 0.1f, -1}, {3, 0.1f, -1}, red), RasterStatus::ok);  // behind the quad
  LineOptions green;
  green.color = {0, 1, 0, 1};
  ASSERT_EQ(r.draw_line({0.1f, -3, 1}, {0.1f, 3, 1}, green), RasterStatus::ok);  // in front
  // From behind the camera through the scene: clipped, not mirrored.
  ASSERT_EQ(r.draw_line({-4, -4, 10}, {-4, -4, -10}, red), RasterStatus::ok);
  ASSERT_EQ(r.end(), RasterStatus::ok);
  int red_in_quad = 0, red_outside = 0, green_px = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const auto p = fb.pixel(x, y);
      const bool is_red = (p & 0xffffff) == 0x0000ff, is_green = (p & 0xffffff) == 0x00ff00;
      const bool in_quad = std::abs(x - 32) < 10 && std::abs(y - 32) < 10;
      if (is_red && in_quad) ++red_in_quad;
      if (is_red && !in_quad) ++red_outside;
      green_px += is_green;
    }
  EXPECT_EQ(red_in_quad, 0);
  EXPECT_GT(red_outside, 20);
  EXPECT_GE(green_px, 60);
}

}  // namespace
}  // namespace cullkit
