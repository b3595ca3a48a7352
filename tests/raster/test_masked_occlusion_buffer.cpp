// MaskedOcclusionBuffer (coverage masks per 32 x 8 tile): every covered pixel is explained by one
// drawn triangle covering its square no nearer than stored (exact double-precision rays), for
// adversarial input (slivers, huge, near-crossing, guard band, 1e10 and 3e38, non-finite); each
// pixel is never tighter than the per-pixel OcclusionBuffer drawing the same triangles and covers
// exactly its pixels for one triangle, and at least its pixels for one near-crossing triangle;
// its scalar, SSE4.1 and AVX2 kernels give identical bits; rectangle tests agree with the stored
// depths; bad input is refused.
#include <cullkit/raster/masked_occlusion_buffer.hpp>
#include <cullkit/raster/occlusion_buffer.hpp>
#include <cullkit/scene/cpu_features.hpp>

#include <gtest/gtest.h>

#include "triangle_soup.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

namespace cullkit {
namespace {

constexpr float inf = std::numeric_limits<float>::infinity();

std::vector<float> depths(const MaskedOcclusionBuffer& b) {
  std::vector<float> d(static_cast<std::size_t>(b.width()) * static_cast<std::size_t>(b.height()));
  EXPECT_TRUE(b.read_depth(d));
  return d;
}

TEST(MaskedOcclusionBuffer, ConservativeAgainstExactGeometry) {
  int covered = 0;
  for (const auto& size : {glm::ivec2(64, 48), glm::ivec2(97, 33), glm::ivec2(31, 9)}) {
    MaskedOcclusionBuffer buf;
    ASSERT_EQ(buf.resize(size.x, size.y), RasterStatus::ok);
    for (unsigned round = 0; round < 60; ++round) {
      const std::vector<glm::vec4> tris =
          adversarial_soup(12, size.x, size.y, 100u * round + static_cast<unsigned>(size.x));
      ASSERT_EQ(buf.begin(soup_near_w), RasterStatus::ok);
      ASSERT_EQ(buf.draw_clip(tris), RasterStatus::ok);
      covered += expect_conservative(buf, tris);
      if (HasFailure()) return;
    }
  }
  EXPECT_GT(covered, 20000);
}

TEST(MaskedOcclusionBuffer, NeverTighterThanThePerPixelBufferAndTheSamePixelsForOneTriangle) {
  const int W = 203, H = 117;
  // The soup's triangles the float path takes (beyond the near plane, finite, near the screen).
  std::vector<glm::vec4> soup = adversarial_soup(3000, W, H, 7u);
  for (std::size_t t = 0; t < soup.size();) {
    bool fast = true;
    for (int k = 0; k < 3; ++k) {
      const glm::vec4& v = soup[t + static_cast<std::size_t>(k)];
      fast = fast && v.w >= soup_near_w && std::fabs(v.x) <= 20.0f * v.w && std::fabs(v.y) <= 20.0f * v.w &&
             std::isfinite(v.z);
    }
    if (fast) {
      t += 3;
    } else {
      soup.erase(soup.begin() + static_cast<std::ptrdiff_t>(t),
                 soup.begin() + static_cast<std::ptrdiff_t>(t + 3));
    }
  }
  // The soup drawn whole: each pixel's bound no nearer than the per-pixel buffer's, and most
  // covered pixels covered here too (the layers merge, so some tightness is lost).
  MaskedOcclusionBuffer masked;
  OcclusionBuffer pixels;
  ASSERT_EQ(masked.resize(W, H), RasterStatus::ok);
  ASSERT_EQ(pixels.resize(W, H), RasterStatus::ok);
  long both = 0, per_pixel = 0;
  for (std::size_t t = 0; t + 3 <= soup.size(); t += 3 * 50) {
    const std::span<const glm::vec4> batch(soup.data() + t, std::min<std::size_t>(150, soup.size() - t));
    ASSERT_EQ(masked.begin(soup_near_w), RasterStatus::ok);
    ASSERT_EQ(pixels.begin(soup_near_w), RasterStatus::ok);
    ASSERT_EQ(masked.draw_clip(batch), RasterStatus::ok);
    ASSERT_EQ(pixels.draw_clip(batch), RasterStatus::ok);
    for (int y = 0; y < H; ++y) {
      for (int x = 0; x < W; ++x) {
        const float m = masked.depth_at(x, y), p = pixels.depth_at(x, y);
        per_pixel += p != inf;
        both += m != inf && p != inf;
        ASSERT_FALSE(m != inf && p == inf) << x << "," << y;
        ASSERT_GE(m, p) << x << "," << y << " at batch " << t / 3;
      }
    }
  }
  EXPECT_EQ(masked.stats().reference, 0u);
  EXPECT_GT(both, per_pixel * 9 / 10) << both << " of " << per_pixel;

  // One ordinary triangle at a time: exactly the per-pixel buffer's pixels, at bounds within
  // the triangle's depth range of its (the tile's smallest plane value instead of the pixel's).
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int round = 0; round < 200; ++round) {
    std::vector<glm::vec4> tri;
    for (int k = 0; k < 3; ++k) {
      const float w = 0.5f + 9.5f * u(rng);
      tri.emplace_back((2.2f * u(rng) - 1.1f) * w, (2.2f * u(rng) - 1.1f) * w, 0.0f, w);
    }
    ASSERT_EQ(masked.begin(soup_near_w), RasterStatus::ok);
    ASSERT_EQ(pixels.begin(soup_near_w), RasterStatus::ok);
    ASSERT_EQ(masked.draw_clip(tri), RasterStatus::ok);
    ASSERT_EQ(pixels.draw_clip(tri), RasterStatus::ok);
    ASSERT_EQ(masked.stats().reference, 0u);
    const float farthest = std::max({tri[0].w, tri[1].w, tri[2].w}) * (1.0f + 1e-5f);
    for (int y = 0; y < H; ++y) {
      for (int x = 0; x < W; ++x) {
        const float m = masked.depth_at(x, y), p = pixels.depth_at(x, y);
        ASSERT_EQ(m == inf, p == inf) << x << "," << y << " round " << round;
        if (m != inf) {
          ASSERT_TRUE(m >= p && m <= farthest) << m << " " << p << " " << farthest;
        }
      }
    }
  }
}

TEST(MaskedOcclusionBuffer, SimdLevelsGiveIdenticalBits) {
  for (const auto& size : {glm::ivec2(512, 256), glm::ivec2(203, 117), glm::ivec2(1920, 1080)}) {
    const std::vector<glm::vec4> tris =
        adversarial_soup(2003, size.x, size.y, 17u + static_cast<unsigned>(size.x));
    std::vector<float> reference;
    MaskedDrawStats reference_stats;
    for (const SimdLevel level : {SimdLevel::scalar, SimdLevel::sse41, SimdLevel::avx2, SimdLevel::avx512}) {
      if ((level == SimdLevel::sse41 && !cpu_has_sse41()) || (level == SimdLevel::avx2 && !cpu_has_avx2()) ||
          (level == SimdLevel::avx512 && !cpu_has_avx512())) {
        continue;
      }
      MaskedOcclusionBuffer buf;
      ASSERT_EQ(buf.resize(size.x, size.y, level), RasterStatus::ok);
      ASSERT_EQ(buf.simd(), level);
      ASSERT_EQ(buf.begin(soup_near_w), RasterStatus::ok);
      ASSERT_EQ(buf.draw_clip(tris), RasterStatus::ok);
      const std::vector<float> d = depths(buf);
      if (level == SimdLevel::scalar) {
        reference = d;
        reference_stats = buf.stats();
        std::size_t covered = 0;
        for (float x : d) covered += x != inf;
        EXPECT_GT(covered, d.size() / 4) << size.x;
        continue;
      }
      ASSERT_EQ(d.size(), reference.size());
      for (std::size_t i = 0; i < d.size(); ++i) {
        ASSERT_EQ(std::memcmp(&d[i], &reference[i], sizeof(float)), 0) << i;
      }
      EXPECT_EQ(buf.stats().tiles_touched, reference_stats.tiles_touched);
      EXPECT_EQ(buf.stats().rejected, reference_stats.rejected);
      EXPECT_EQ(buf.stats().reference, reference_stats.reference);
    }
  }
}

TEST(MaskedOcclusionBuffer, NearCrossingTrianglesCoverThePerPixelBuffersPixels) {
  // One triangle at a time with a vertex before the near plane (a quarter of them behind the
  // eye), small and large, all drawn by the double-precision reference, which solves only the
  // rows the triangle's part beyond the near plane can reach: every row the per-pixel buffer
  // covers is covered here too, and (nearly) every pixel of it.
  const int W = 203, H = 117;
  MaskedOcclusionBuffer masked;
  OcclusionBuffer pixels;
  ASSERT_EQ(masked.resize(W, H), RasterStatus::ok);
  ASSERT_EQ(pixels.resize(W, H), RasterStatus::ok);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  long both = 0, per_pixel = 0, rows = 0;
  for (int round = 0; round < 400; ++round) {
    const float extent = round % 2 ? 0.1f : 1.5f;
    const float cx = 2.2f * u(rng) - 1.1f, cy = 2.2f * u(rng) - 1.1f;
    std::vector<glm::vec4> tri;
    for (int k = 0; k < 3; ++k) {
      const float w = k == 0 ? 0.5f * u(rng) - (round % 4 == 0 ? 0.5f : 0.0f) : 0.5f + 2.0f * u(rng);
      const float s = std::max(w, 0.3f);
      tri.emplace_back((cx + extent * (2.0f * u(rng) - 1.0f)) * s, (cy + extent * (2.0f * u(rng) - 1.0f)) * s,
                       0.0f, w);
    }
    ASSERT_EQ(masked.begin(soup_near_w), RasterStatus::ok);
    ASSERT_EQ(pixels.begin(soup_near_w), RasterStatus::ok);
    ASSERT_EQ(masked.draw_clip(tri), RasterStatus::ok);
    ASSERT_EQ(pixels.draw_clip(tri), RasterStatus::ok);
    ASSERT_EQ(masked.stats().reference, 1u) << "round " << round;
    for (int y = 0; y < H; ++y) {
      bool row_masked = false, row_pixels = false;
      for (int x = 0; x < W; ++x) {
        const bool m = masked.depth_at(x, y) != inf, p = pixels.depth_at(x, y) != inf;
        per_pixel += p, both += m && p;
        row_masked |= m, row_pixels |= p;
      }
      rows += row_pixels;
      ASSERT_TRUE(row_masked || !row_pixels) << "row " << y << " of round " << round;
    }
  }
  EXPECT_GT(rows, 2000);
  EXPECT_GE(both, per_pixel * 999 / 1000) << both << " of " << per_pixel;
}

TEST(MaskedOcclusionBuffer, HugeAndNearCrossingTrianglesFillTheViewport) {
  // |x|, |y| = 1e10 and 3e38 around the viewport, and a quad reaching behind the eye: every pixel
  // filled at the right depth; a NaN triangle draws nothing and counts as rejected.
  for (const float big : {1e10f, 3e38f}) {
    const std::vector<glm::vec4> tris = huge_and_nan_triangles(big);
    MaskedOcclusionBuffer buf;
    ASSERT_EQ(buf.resize(128, 64), RasterStatus::ok);
    ASSERT_EQ(buf.begin(soup_near_w), RasterStatus::ok);
    ASSERT_EQ(buf.draw_clip(tris), RasterStatus::ok);
    EXPECT_EQ(pixels_outside_depth(buf, 2.0f, 2.001f), 0) << big;
    EXPECT_EQ(buf.stats().triangles, 3u);
    EXPECT_EQ(buf.stats().rejected, 2u);
  }
  // A floor from the eye's feet to the horizon: y = -1 in view space, vertices at view depth
  // -1 (behind the eye) to 100. Where the exact floor lies beyond the near plane it is drawn.
  const glm::vec4 a{-100, -1, 0, -1}, b{100, -1, 0, -1}, c{100, -1, 0, 100}, d{-100, -1, 0, 100};
  const std::vector<glm::vec4> floor = {a, b, c, a, c, d};
  MaskedOcclusionBuffer buf;
  ASSERT_EQ(buf.resize(96, 64), RasterStatus::ok);
  ASSERT_EQ(buf.begin(soup_near_w), RasterStatus::ok);
  ASSERT_EQ(buf.draw_clip(floor), RasterStatus::ok);
  EXPECT_EQ(buf.stats().reference, 2u);
  EXPECT_GT(expect_conservative(buf, floor), 96 * 64 / 3);
}

TEST(MaskedOcclusionBuffer, RectangleTestsAgreeWithTheStoredDepths) {
  const int W = 150, H = 70;
  MaskedOcclusionBuffer buf;
  ASSERT_EQ(buf.resize(W, H), RasterStatus::ok);
  ASSERT_EQ(buf.begin(soup_near_w), RasterStatus::ok);
  ASSERT_EQ(buf.draw_clip(adversarial_soup(300, W, H, 9u)), RasterStatus::ok);
  std::mt19937 rng(4);
  std::uniform_int_distribution<int> px(-5, W + 5), py(-5, H + 5);
  std::uniform_real_distribution<float> depth(0.5f, 12.0f);
  int hidden = 0, visible = 0;
  for (int i = 0; i < 20000; ++i) {
    int x0 = px(rng), x1 = px(rng), y0 = py(rng), y1 = py(rng);
    if (i % 2 == 0) x1 = x0 + (x1 & 15), y1 = y0 + (y1 & 7);  // small rectangles, some hidden
    const OcclusionRect rect{x0, y0, x1, y1};
    const float nearest = depth(rng);
    // Brute force over the stored depths, with a margin around the test's threshold.
    bool all_nearer = true, some_farther = false, empty = true;
    for (int y = std::max(y0, 0); y <= std::min(y1, H - 1); ++y) {
      for (int x = std::max(x0, 0); x <= std::min(x1, W - 1); ++x) {
        empty = false;
        const float d = buf.depth_at(x, y);
        all_nearer = all_nearer && d < nearest * (1.0f - 1e-4f);
        some_farther = some_farther || d > nearest * (1.0f - 1e-6f);
      }
    }
    const bool v = buf.rect_visible(rect, nearest);
    if (empty) {
      EXPECT_FALSE(v);
    } else if (all_nearer) {
      EXPECT_FALSE(v) << x0 << "," << y0 << " " << x1 << "," << y1 << " at " << nearest;
      ++hidden;
    } else if (some_farther) {
      EXPECT_TRUE(v) << x0 << "," << y0 << " " << x1 << "," << y1 << " at " << nearest;
      ++visible;
    }
    if (HasFailure()) return;
  }
  EXPECT_GT(hidden, 500);
  EXPECT_GT(visible, 500);
}

TEST(MaskedOcclusionBuffer, BadInputIsRefused) {
  MaskedOcclusionBuffer buf;
  EXPECT_EQ(buf.resize(0, 10), RasterStatus::bad_argument);
  EXPECT_EQ(buf.resize(10, 5000), RasterStatus::bad_argument);
  ASSERT_EQ(buf.resize(64, 32), RasterStatus::ok);
  EXPECT_EQ(buf.begin(0.0f), RasterStatus::bad_argument);
  EXPECT_EQ(buf.begin(std::nanf("")), RasterStatus::bad_argument);
  EXPECT_EQ(buf.begin(inf), RasterStatus::bad_argument);
  ASSERT_EQ(buf.begin(1.0f), RasterStatus::ok);
  const std::vector<glm::vec4> two = {{0, 0, 0, 1}, {1, 0, 0, 1}};
  EXPECT_EQ(buf.draw_clip(two), RasterStatus::bad_index);
  const std::vector<glm::vec4> bad = {{inf, 0, 0, 1},           {1, 0, 0, 1}, {0, 1, 0, 1},
                                      {0, 0, 0, std::nanf("")}, {1, 0, 0, 1}, {0, 1, 0, 1}};
  EXPECT_EQ(buf.draw_clip(bad), RasterStatus::ok);
  EXPECT_EQ(buf.stats().rejected, 2u);
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 64; ++x) ASSERT_EQ(buf.depth_at(x, y), inf);
  }
  EXPECT_EQ(buf.depth_at(-1, 0), inf);
  EXPECT_EQ(buf.depth_at(64, 0), inf);
  std::vector<float> wrong(10);
  EXPECT_FALSE(buf.read_depth(wrong));
  EXPECT_FALSE(buf.rect_visible({70, 0, 80, 5}, 1.0f));  // off the buffer: empty, hidden
  EXPECT_TRUE(buf.rect_visible({0, 0, 5, 5}, 1.0f));
}

}  // namespace
}  // namespace cullkit
