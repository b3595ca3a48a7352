// OcclusionBuffer: a triangle whose every tile already holds its nearest vertex's depth (or its
// neighbours') or nearer is skipped before its setup (OccluderDrawStats::hidden), and skipping
// changes no pixel: the buffer equals the per-pixel nearest of every quad drawn alone into an
// empty buffer (where nothing is skipped), bit for bit.
#include <cullkit/raster/camera.hpp>
#include <cullkit/raster/occlusion_buffer.hpp>

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>
#include "occlusion_exact.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <span>
#include <utility>
#include <vector>

namespace cullkit {
namespace {

constexpr int W = 96, H = 64;
constexpr float near_w = 0.5f;

glm::mat4 camera() {
  return perspective_matrix(glm::radians(60.0f), 1.5f, near_w, 100.0f, DepthConvention::standard) *
         look_at_matrix(glm::vec3(0.0f), glm::vec3(0, 0, -1), glm::vec3(0, 1, 0));
}

std::vector<float> depth_of(const OcclusionBuffer& b) {
  std::vector<float> d(static_cast<std::size_t>(W) * H);
  EXPECT_TRUE(b.read_depth(d));
  return d;
}

TEST(OcclusionHiddenSkip, FrontToBackQuadsMatchEachQuadAlone) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const glm::mat4 vp = camera();
  std::uint64_t skipped = 0;
  for (int round = 0; round < 20; ++round) {
    // Quads (two triangles sharing the diagonal, so they cover whole tiles) of all sizes and
    // slants, roughly front to back as the culler draws (many behind nearer ones, some not).
    std::vector<glm::vec3> p;
    std::vector<std::uint32_t> idx;
    constexpr int quads = 40;
    for (int q = 0; q < quads; ++q) {
      const float z = -3.0f - 0.3f * static_cast<float>(q) + 1.5f * u(rng);
      const glm::vec3 c(u(rng) * 2.0f, u(rng) * 1.5f, z);
      const float sx = 0.1f + 2.0f * std::fabs(u(rng)), sy = 0.1f + 2.0f * std::fabs(u(rng));
      const float tilt = 0.6f * u(rng);
      const auto base = static_cast<std::uint32_t>(p.size());
      p.push_back(c + glm::vec3(-sx, -sy, -tilt));
      p.push_back(c + glm::vec3(sx, -sy, tilt));
      p.push_back(c + glm::vec3(sx, sy, tilt));
      p.push_back(c + glm::vec3(-sx, sy, -tilt));
      for (std::uint32_t k : {0u, 1u, 2u, 0u, 2u, 3u}) idx.push_back(base + k);
    }
    std::vector<std::uint32_t> opp(idx.size());
    ASSERT_TRUE(build_opposite_vertices(idx, opp));
    OcclusionBuffer all;
    ASSERT_EQ(all.resize(W, H), RasterStatus::ok);
    ASSERT_EQ(all.begin(near_w), RasterStatus::ok);
    ASSERT_EQ(all.draw(vp, p, idx, opp, OccluderCoverage::triangles_only), RasterStatus::ok);
    skipped += all.stats().hidden;
    std::vector<float> nearest(static_cast<std::size_t>(W) * H, std::numeric_limits<float>::infinity());
    OcclusionBuffer one;
    ASSERT_EQ(one.resize(W, H), RasterStatus::ok);
    for (std::size_t t = 0; t < idx.size(); t += 6) {
      std::vector<std::uint32_t> qi(idx.begin() + static_cast<std::ptrdiff_t>(t),
                                    idx.begin() + static_cast<std::ptrdiff_t>(t + 6));
      std::vector<std::uint32_t> qo(6);
      ASSERT_TRUE(build_opposite_vertices(qi, qo));
      ASSERT_EQ(one.begin(near_w), RasterStatus::ok);
      ASSERT_EQ(one.draw(vp, p, qi, qo, OccluderCoverage::triangles_only), RasterStatus::ok);
      ASSERT_EQ(one.stats().hidden, 0u);  // a reference without skips
      const std::vector<float> d = depth_of(one);
      for (std::size_t i = 0; i < d.size(); ++i) nearest[i] = std::min(nearest[i], d[i]);
    }
    const std::vector<float> d = depth_of(all);
    for (std::size_t i = 0; i < d.size(); ++i) {
      ASSERT_EQ(d[i], nearest[i]) << "round " << round << " pixel " << i;
    }
  }
  EXPECT_GT(skipped, 500u) << skipped;  // the skip was exercised
}

// A mesh with its opposite-vertex table.
struct TestMesh {
  std::vector<glm::vec3> p;
  std::vector<std::uint32_t> idx, opp;
};

TestMesh with_neighbours(std::vector<glm::vec3> p, std::vector<std::uint32_t> idx) {
  TestMesh m{std::move(p), std::move(idx), {}};
  m.opp.resize(m.idx.size());
  EXPECT_TRUE(build_opposite_vertices(m.idx, m.opp));
  return m;
}

// A wall filling the view at depth 3 (two triangles).
TestMesh wall_mesh() {
  return with_neighbours({{-10, -10, -3}, {10, -10, -3}, {10, 10, -3}, {-10, 10, -3}}, {0, 1, 2, 0, 2, 3});
}

// A closed box (every edge with a neighbour).
TestMesh closed_box(const glm::vec3& lo, const glm::vec3& hi) {
  std::vector<glm::vec3> p;
  std::vector<std::uint32_t> idx;
  box_mesh(lo, hi, p, idx);
  return with_neighbours(std::move(p), std::move(idx));
}

// Sizes the buffer, begins a frame and draws the wall.
void begin_with_wall(OcclusionBuffer& b, const glm::mat4& vp) {
  const TestMesh wall = wall_mesh();
  ASSERT_EQ(b.resize(W, H), RasterStatus::ok);
  ASSERT_EQ(b.begin(near_w), RasterStatus::ok);
  ASSERT_EQ(b.draw(vp, wall.p, wall.idx, wall.opp), RasterStatus::ok);
}

TEST(OcclusionHiddenSkip, MeshBehindAWallIsSkippedWholeWithItsNeighbours) {
  const glm::mat4 vp = camera();
  // A wall filling the view at depth 3, then a closed box behind it.
  const TestMesh box = closed_box({-1, -1, -8}, {1, 1, -6});
  OcclusionBuffer b;
  begin_with_wall(b, vp);
  ASSERT_FALSE(HasFatalFailure());
  const std::vector<float> before = depth_of(b);
  const OccluderDrawStats s0 = b.stats();
  ASSERT_EQ(b.draw(vp, box.p, box.idx, box.opp, OccluderCoverage::triangles_only), RasterStatus::ok);
  const OccluderDrawStats s1 = b.stats();
  EXPECT_EQ(s1.tiles_touched, s0.tiles_touched);
  // Every box triangle covering a pixel square was skipped (the others are rejected first).
  EXPECT_EQ((s1.hidden - s0.hidden) + (s1.rejected - s0.rejected), 12u);
  EXPECT_GT(s1.hidden - s0.hidden, 0u);
  EXPECT_EQ(depth_of(b), before);
  // In front of the wall the same box is drawn.
  const TestMesh near_box = closed_box({-1, -1, -2.5f}, {1, 1, -1.5f});
  ASSERT_EQ(b.draw(vp, near_box.p, near_box.idx, near_box.opp, OccluderCoverage::triangles_only),
            RasterStatus::ok);
  EXPECT_GT(b.stats().tiles_touched, s1.tiles_touched);
  EXPECT_LT(b.depth_at(W / 2, H / 2), 2.6f);
}

TEST(OcclusionHiddenSkip, ConvexOccluderBehindAWallIsSkipped) {
  const glm::mat4 vp = camera();
  const auto convex_box = [](const glm::vec3& lo, const glm::vec3& hi, std::vector<glm::vec3>& v,
                             std::vector<std::uint32_t>& planes) {
    std::vector<glm::vec3> p;
    std::vector<std::uint32_t> idx;
    box_mesh(lo, hi, p, idx);
    return build_convex_occluder(p, idx, v, planes);
  };
  std::vector<glm::vec3> far_v, near_v;
  std::vector<std::uint32_t> far_planes, near_planes;
  ASSERT_TRUE(convex_box({-1, -1, -8}, {1, 1, -6}, far_v, far_planes));
  ASSERT_TRUE(convex_box({-1, -1, -2.5f}, {1, 1, -1.5f}, near_v, near_planes));
  OcclusionBuffer b;
  begin_with_wall(b, vp);
  ASSERT_FALSE(HasFatalFailure());
  const std::vector<float> before = depth_of(b);
  const OccluderDrawStats s0 = b.stats();
  ASSERT_EQ(b.draw_convex(vp, far_v, far_planes), RasterStatus::ok);
  EXPECT_EQ(b.stats().hidden, s0.hidden + 1);
  EXPECT_EQ(b.stats().convex_draws, s0.convex_draws);
  EXPECT_EQ(depth_of(b), before);
  ASSERT_EQ(b.draw_convex(vp, near_v, near_planes), RasterStatus::ok);
  EXPECT_EQ(b.stats().hidden, s0.hidden + 1);
  EXPECT_EQ(b.stats().convex_draws, s0.convex_draws + 1);
  EXPECT_LT(b.depth_at(W / 2, H / 2), 2.6f);
}

}  // namespace
}  // namespace cullkit
