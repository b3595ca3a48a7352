// The span fill of OcclusionBuffer::draw_clip (raster/src/occlusion_span_fill.hpp): its scalar,
// SSE4.1 and AVX2 builds write identical bits, and every pixel it covers is a pixel square that
// lies inside the exact triangle (double-precision rays through its corners and centre) with a
// stored depth no nearer than the exact farthest point over the square. Random and adversarial
// triangles: slivers, huge, near-crossing, axis-aligned edges on pixel corners, the guard band,
// |x|, |y| = 1e10 and 3e38, non-finite.
#include "../../raster/src/occlusion_span_fill.hpp"

#include <cullkit/raster/occlusion_buffer.hpp>
#include <cullkit/scene/cpu_features.hpp>

#include <gtest/gtest.h>

#include "occlusion_exact.hpp"
#include "simd_identical.hpp"
#include "triangle_soup.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

namespace cullkit {
namespace {

constexpr float inf = std::numeric_limits<float>::infinity();
constexpr float near_w = soup_near_w;

TEST(OcclusionSpanFill, SimdBuildsGiveIdenticalBits) {
  for (const auto& size : {glm::ivec2(512, 256), glm::ivec2(203, 117), glm::ivec2(1920, 1080)}) {
    // 2003 triangles: the last batch is partial.
    const std::vector<glm::vec4> tris =
        adversarial_soup(2003, size.x, size.y, 11u + static_cast<unsigned>(size.x));
    std::vector<float> depth;
    OccluderDrawStats stats;
    ASSERT_NO_FATAL_FAILURE(test::expect_identical_at_levels(
        tris, size, near_w, OcclusionProjection::perspective,
        {SimdLevel::scalar, SimdLevel::sse41, SimdLevel::avx2}, depth, stats));
    EXPECT_EQ(stats.triangles, 2003u);
    std::size_t covered = 0;
    for (float d : depth) covered += d != inf;
    EXPECT_GT(covered, depth.size() / 4) << size.x;
  }
}

TEST(OcclusionSpanFill, KernelBuildsAgreeOnEveryBatch) {
  // The kernels called directly, batch by batch, on the same buffer state.
  const int W = 203, H = 117, tiles_x = (W + 7) / 8, tiles_y = (H + 7) / 8;
  const std::vector<glm::vec4> tris = adversarial_soup(800, W, H, 5u);
  // Buffers start clean (unwritten garbage, dirty flags 0): the kernel clears what it touches.
  std::vector<float> ref(static_cast<std::size_t>(tiles_x * tiles_y) * 64, -7.0f);
  std::vector<float> ref_min(static_cast<std::size_t>(tiles_x * tiles_y), 0.0f);
  std::vector<float> sse = ref, sse_min = ref_min, avx = ref, avx_min = ref_min;
  std::vector<std::uint8_t> ref_dirty(ref_min.size(), 0), sse_dirty = ref_dirty, avx_dirty = ref_dirty;
  const auto target = [&](std::vector<float>& d, std::vector<float>& m, std::vector<std::uint8_t>& dirty) {
    return detail::OcclusionSpanFillTarget{d.data(), m.data(), dirty.data(), W, H, tiles_x, 0.5000006f};
  };
  for (std::size_t t = 0; t + 24 <= tris.size(); t += 24) {
    const int count = 1 + static_cast<int>((t / 24) % 8);
    const auto a = detail::occlusion_span_fill_scalar(&tris[t], count, target(ref, ref_min, ref_dirty));
    if (cpu_has_sse41()) {
      const auto b = detail::occlusion_span_fill_sse41(&tris[t], count, target(sse, sse_min, sse_dirty));
      ASSERT_EQ(a.reference, b.reference);
      ASSERT_EQ(a.rejected, b.rejected);
      ASSERT_EQ(a.tiles_touched, b.tiles_touched);
      ASSERT_EQ(std::memcmp(ref.data(), sse.data(), ref.size() * sizeof(float)), 0) << t;
      ASSERT_EQ(std::memcmp(ref_min.data(), sse_min.data(), ref_min.size() * sizeof(float)), 0) << t;
      ASSERT_EQ(ref_dirty, sse_dirty) << t;
    }
    if (cpu_has_avx2()) {
      const auto b = detail::occlusion_span_fill_avx2(&tris[t], count, target(avx, avx_min, avx_dirty));
      ASSERT_EQ(a.reference, b.reference);
      ASSERT_EQ(a.rejected, b.rejected);
      ASSERT_EQ(a.tiles_touched, b.tiles_touched);
      ASSERT_EQ(std::memcmp(ref.data(), avx.data(), ref.size() * sizeof(float)), 0) << t;
      ASSERT_EQ(std::memcmp(ref_min.data(), avx_min.data(), ref_min.size() * sizeof(float)), 0) << t;
      ASSERT_EQ(ref_dirty, avx_dirty) << t;
    }
    EXPECT_LE(a.drawn + static_cast<std::uint32_t>(__builtin_popcount(a.reference)),
              static_cast<std::uint32_t>(count));
  }
}

TEST(OcclusionSpanFill, ConservativeAgainstExactGeometry) {
  // One buffer per level reused frame after frame: begin() clears tiles lazily, so a tile this
  // frame's draw touches first must not keep the previous frame's depths.
  int covered = 0;
  for (const auto& size : {glm::ivec2(64, 48), glm::ivec2(97, 33)}) {
    OcclusionBuffer bufs[2];
    ASSERT_EQ(bufs[0].resize(size.x, size.y, SimdLevel::scalar), RasterStatus::ok);
    ASSERT_EQ(bufs[1].resize(size.x, size.y, SimdLevel::best), RasterStatus::ok);
    for (unsigned round = 0; round < 40; ++round) {
      const std::vector<glm::vec4> tris =
          adversarial_soup(12, size.x, size.y, 100u * round + static_cast<unsigned>(size.x));
      for (OcclusionBuffer& buf : bufs) {
        ASSERT_EQ(buf.begin(near_w), RasterStatus::ok);
        ASSERT_EQ(buf.draw_clip(tris), RasterStatus::ok);
        covered += expect_conservative(buf, tris);
        if (HasFailure()) return;
      }
    }
  }
  EXPECT_GT(covered, 20000);
}

TEST(OcclusionSpanFill, TightAgainstExactCoverage) {
  // Single ordinary triangles: nearly every pixel square inside the exact triangle with 0.01 px to
  // spare is covered, at a depth within 1e-4 of the exact farthest corner.
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const int W = 160, H = 96;
  long inside = 0, hit = 0, tight = 0;
  for (int round = 0; round < 60; ++round) {
    std::vector<glm::vec4> tri;
    for (int k = 0; k < 3; ++k) {
      const float w = 0.5f + 9.5f * u(rng);
      tri.emplace_back((2.0f * u(rng) - 1.0f) * w, (2.0f * u(rng) - 1.0f) * w, 0.0f, w);
    }
    OcclusionBuffer buf;
    ASSERT_EQ(buf.resize(W, H), RasterStatus::ok);
    ASSERT_EQ(buf.begin(near_w), RasterStatus::ok);
    ASSERT_EQ(buf.draw_clip(tri), RasterStatus::ok);
    expect_conservative(buf, tri);
    for (int y = 0; y < H; ++y) {
      for (int x = 0; x < W; ++x) {
        double farthest = 0.0;
        for (const auto& s : {glm::dvec2(-0.01, -0.01), glm::dvec2(1.01, -0.01), glm::dvec2(-0.01, 1.01),
                              glm::dvec2(1.01, 1.01)}) {
          farthest = std::max(
              farthest, ray_hit_w(tri.data(), (x + s.x) / W * 2.0 - 1.0, 1.0 - (y + s.y) / H * 2.0, 0.5));
        }
        if (farthest == std::numeric_limits<double>::infinity()) continue;
        ++inside;
        const float d = buf.depth_at(x, y);
        hit += d != inf;
        tight += static_cast<double>(d) <= farthest * (1.0 + 1e-4);
      }
    }
  }
  ASSERT_GT(inside, 20000);
  EXPECT_GE(hit, inside * 999 / 1000) << hit << " of " << inside;
  EXPECT_GE(tight, inside * 99 / 100) << tight << " of " << inside;
}

TEST(OcclusionSpanFill, PixelCornerTriangleCoversItsInterior) {
  // A right triangle with vertices on pixel corners, (8, 8), (8 + n, 8), (8, 8 + n): the squares
  // strictly inside (off the legs, i + j + 2 < n from the right angle) are covered, none crossing
  // the hypotenuse (squares touching an edge may go either way: the margins are outward).
  const int W = 64, H = 64, n = 40;
  const auto clip = [&](float px, float py) {
    return glm::vec4((2.0f * px / W - 1.0f) * 3.0f, (1.0f - 2.0f * py / H) * 3.0f, 0.0f, 3.0f);
  };
  const std::vector<glm::vec4> tri = {clip(8, 8), clip(8 + n, 8), clip(8, 8 + n)};
  OcclusionBuffer buf;
  ASSERT_EQ(buf.resize(W, H), RasterStatus::ok);
  ASSERT_EQ(buf.begin(near_w), RasterStatus::ok);
  ASSERT_EQ(buf.draw_clip(tri), RasterStatus::ok);
  expect_conservative(buf, tri);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const float d = buf.depth_at(8 + i, 8 + j);
      if (i > 0 && j > 0 && i + j + 2 < n) {
        EXPECT_TRUE(d >= 3.0f && d < 3.0001f) << i << "," << j << ": " << d;
      } else if (i + j + 2 > n) {
        EXPECT_EQ(d, inf) << i << "," << j;
      }
    }
  }
  EXPECT_EQ(buf.depth_at(7, 8), inf);
  EXPECT_EQ(buf.depth_at(8, 7), inf);
}

TEST(OcclusionSpanFill, LargeAndNonFiniteCoordinatesGoToTheReference) {
  // Beyond the guard band or non-finite: the double-precision reference draws (or rejects) them,
  // so a triangle with |x|, |y| = 1e10 or 3e38 around the viewport still fills it, a NaN one
  // draws nothing, and the counters add up.
  for (const float big : {1e10f, 3e38f}) {
    const std::vector<glm::vec4> tris = huge_and_nan_triangles(big);
    OcclusionBuffer buf;
    ASSERT_EQ(buf.resize(128, 64), RasterStatus::ok);
    ASSERT_EQ(buf.begin(near_w), RasterStatus::ok);
    ASSERT_EQ(buf.draw_clip(tris), RasterStatus::ok);
    EXPECT_EQ(pixels_outside_depth(buf, 2.0f, 2.001f), 0) << big;
    EXPECT_EQ(buf.stats().triangles, 3u);
    EXPECT_EQ(buf.stats().rejected, 2u);
  }
}

}  // namespace
}  // namespace cullkit
