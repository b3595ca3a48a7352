// OcclusionBuffer: conservative against exact ray casts (every point of a covered pixel beyond the
// stored depth is behind a drawn triangle), watertight across shared edges, exact clipping of
// huge and near-crossing triangles, identical kernels, rectangle tests against a per-pixel loop.
#include <cullkit/raster/camera.hpp>
#include <cullkit/raster/occlusion_buffer.hpp>
#include <cullkit/scene/cpu_features.hpp>

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>
#include "occlusion_exact.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

namespace cullkit {
namespace {

constexpr float inf = std::numeric_limits<float>::infinity();

// A closed sphere of `rings` x `segments` quads (poles as fans, the seam shared: every edge has
// one consistently oriented neighbour), outward counter-clockwise.
// Four random boxes and eight loose triangles (some crossing the near plane) in front of a camera
// at `origin` looking down -z.
void random_soup(std::mt19937& rng, const glm::vec3& origin, std::vector<glm::vec3>& p,
                 std::vector<std::uint32_t>& idx) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int b = 0; b < 4; ++b) {
    const glm::vec3 c = origin + glm::vec3(u(rng) * 4.0f, u(rng) * 3.0f, -6.0f + u(rng) * 4.0f);
    const glm::vec3 e(0.5f + std::fabs(u(rng)) * 2.0f, 0.5f + std::fabs(u(rng)) * 2.0f,
                      0.3f + std::fabs(u(rng)));
    box_mesh(c - e, c + e, p, idx);
  }
  for (int t = 0; t < 8; ++t) {
    for (int k = 0; k < 3; ++k) {
      p.push_back(origin + glm::vec3(u(rng) * 5.0f, u(rng) * 4.0f, -3.0f + u(rng) * 3.5f));
      idx.push_back(static_cast<std::uint32_t>(p.size() - 1));
    }
  }
}

// Sizes `buf` to w x h, begins a frame with near plane `near` and draws the mesh with its
// opposite-vertex table.
void draw_with_neighbours(OcclusionBuffer& buf, const glm::mat4& vp, const std::vector<glm::vec3>& p,
                          const std::vector<std::uint32_t>& idx, int w, int h, float near) {
  std::vector<std::uint32_t> opp(idx.size());
  ASSERT_TRUE(build_opposite_vertices(idx, opp));
  ASSERT_EQ(buf.resize(w, h), RasterStatus::ok);
  ASSERT_EQ(buf.begin(near), RasterStatus::ok);
  ASSERT_EQ(buf.draw(vp, p, idx, opp), RasterStatus::ok);
}

void sphere_mesh(const glm::vec3& c, float r, int rings, int segments, std::vector<glm::vec3>& p,
                 std::vector<std::uint32_t>& idx) {
  const auto base = static_cast<std::uint32_t>(p.size());
  p.push_back(c + glm::vec3(0, r, 0));
  for (int i = 1; i < rings; ++i) {
    const float th = 3.14159265f * static_cast<float>(i) / static_cast<float>(rings);
    for (int j = 0; j < segments; ++j) {
      const float ph = 6.2831853f * static_cast<float>(j) / static_cast<float>(segments);
      p.push_back(c + r * glm::vec3(std::sin(th) * std::cos(ph), std::cos(th), -std::sin(th) * std::sin(ph)));
    }
  }
  p.push_back(c + glm::vec3(0, -r, 0));
  const auto ring = [&](int i, int j) {
    return base + 1 + static_cast<std::uint32_t>((i - 1) * segments + (j % segments));
  };
  const std::uint32_t south = base + 1 + static_cast<std::uint32_t>((rings - 1) * segments);
  for (int j = 0; j < segments; ++j) {
    idx.insert(idx.end(), {base, ring(1, j), ring(1, j + 1)});
    for (int i = 1; i + 1 < rings; ++i) {
      idx.insert(idx.end(), {ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)});
      idx.insert(idx.end(), {ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    }
    idx.insert(idx.end(), {ring(rings - 1, j), south, ring(rings - 1, j + 1)});
  }
}

// A 64 x 48 buffer holding one union-only draw of the mesh (its adjacency built here).
OcclusionBuffer union_only_buffer(const glm::mat4& vp, const std::vector<glm::vec3>& p,
                                  const std::vector<std::uint32_t>& idx) {
  std::vector<std::uint32_t> opp(idx.size());
  EXPECT_TRUE(build_opposite_vertices(idx, opp));
  OcclusionBuffer buf;
  EXPECT_EQ(buf.resize(64, 48), RasterStatus::ok);
  EXPECT_EQ(buf.begin(0.5f), RasterStatus::ok);
  EXPECT_EQ(buf.draw(vp, p, idx, opp, OccluderCoverage::union_only), RasterStatus::ok);
  return buf;
}

std::vector<glm::vec4> to_clip(const glm::mat4& m, const std::vector<glm::vec3>& p,
                               const std::vector<std::uint32_t>& idx) {
  std::vector<glm::vec4> out;
  for (std::uint32_t i : idx) out.push_back(m * glm::vec4(p[i], 1.0f));
  return out;
}

// The exact clip coordinates (double; the products of the float inputs are exact).
std::vector<glm::dvec4> to_clip_exact(const glm::mat4& m, const std::vector<glm::vec3>& p,
                                      const std::vector<std::uint32_t>& idx) {
  std::vector<glm::dvec4> out;
  for (std::uint32_t i : idx) out.push_back(glm::dmat4(m) * glm::dvec4(glm::dvec3(p[i]), 1.0));
  return out;
}

// A camera at `eye` looking down -z, near 0.05 (a small near plane and large world coordinates
// are where float transforms lose most: the products cancel to a small difference).
glm::mat4 view_projection_at(const glm::vec3& eye) {
  return perspective_matrix(glm::radians(60.0f), 1.5f, 0.05f, 100.0f, DepthConvention::standard) *
         look_at_matrix(eye, eye + glm::vec3(0, 0, -1), glm::vec3(0, 1, 0));
}

TEST(OcclusionBuffer, RandomSoupsAreConservativeAgainstExactRays) {
  std::mt19937 rng(7);
  const glm::mat4 vp = test_view_projection();
  for (int round = 0; round < 6; ++round) {
    std::vector<glm::vec3> p;
    std::vector<std::uint32_t> idx;
    random_soup(rng, glm::vec3(0.0f), p, idx);
    OcclusionBuffer buf;
    draw_with_neighbours(buf, vp, p, idx, 48, 32, 0.5f);
    const int covered = expect_conservative(buf, to_clip(vp, p, idx), 0.5);
    EXPECT_GT(covered, 100) << "round " << round;
  }
}

TEST(OcclusionBuffer, SharedEdgesAreWatertight) {
  // A wall of two triangles filling most of the view: with adjacency every pixel inside the
  // silhouette is covered; without it the diagonal stays open.
  const glm::mat4 vp = test_view_projection();
  const std::vector<glm::vec3> p = {{-3, -2, -5}, {3, -2, -5}, {3, 2, -5}, {-3, 2, -5}};
  const std::vector<std::uint32_t> idx = {0, 1, 2, 0, 2, 3};
  std::vector<std::uint32_t> opp(idx.size());
  ASSERT_TRUE(build_opposite_vertices(idx, opp));
  const auto count = [&](bool adjacency) {
    OcclusionBuffer buf;
    EXPECT_EQ(buf.resize(96, 64), RasterStatus::ok);
    EXPECT_EQ(buf.begin(0.5f), RasterStatus::ok);
    EXPECT_EQ(buf.draw(vp, p, idx,
                       adjacency ? std::span<const std::uint32_t>(opp) : std::span<const std::uint32_t>()),
              RasterStatus::ok);
    expect_conservative(buf, to_clip(vp, p, idx), 0.5);
    // Pixels whose square lies inside the wall's projection by more than a pixel.
    const glm::vec4 a = vp * glm::vec4(p[0], 1.0f), c = vp * glm::vec4(p[2], 1.0f);
    const double x0 = (a.x / a.w + 1) * 48, x1 = (c.x / c.w + 1) * 48;
    const double y0 = (1 - c.y / c.w) * 32, y1 = (1 - a.y / a.w) * 32;
    int open = 0, interior = 0;
    for (int y = 0; y < 64; ++y) {
      for (int x = 0; x < 96; ++x) {
        if (x < x0 + 1 || x + 1 > x1 - 1 || y < y0 + 1 || y + 1 > y1 - 1) continue;
        ++interior;
        open += buf.depth_at(x, y) == inf;
      }
    }
    EXPECT_GT(interior, 1000);
    return open;
  };
  EXPECT_EQ(count(true), 0);
  EXPECT_GT(count(false), 50);
}

TEST(OcclusionBuffer, ClosedBoxCoversItsSilhouetteInterior) {
  const glm::mat4 vp =
      test_view_projection() * glm::rotate(glm::mat4(1.0f), 0.4f, glm::vec3(0.3f, 1.0f, 0.1f));
  std::vector<glm::vec3> p;
  std::vector<std::uint32_t> idx;
  box_mesh({-1, -1, -7}, {1, 1, -5}, p, idx);
  std::vector<std::uint32_t> opp(idx.size());
  ASSERT_TRUE(build_opposite_vertices(idx, opp));
  for (std::uint32_t o : opp) EXPECT_NE(o, no_opposite_vertex);  // closed: every edge has a neighbour
  OcclusionBuffer buf;
  ASSERT_EQ(buf.resize(64, 64), RasterStatus::ok);
  ASSERT_EQ(buf.begin(0.5f), RasterStatus::ok);
  ASSERT_EQ(buf.draw(vp, p, idx, opp), RasterStatus::ok);
  const std::vector<glm::vec4> clip = to_clip(vp, p, idx);
  expect_conservative(buf, clip, 0.5);
  // A pixel whose 3 x 3 neighbourhood is entirely hit by exact rays must be covered.
  int open = 0;
  for (int y = 1; y < 63; ++y) {
    for (int x = 1; x < 63; ++x) {
      bool inside = true;
      for (int sy = -1; sy <= 2 && inside; ++sy) {
        for (int sx = -1; sx <= 2 && inside; ++sx) {
          const double xn = (x + sx) / 32.0 - 1.0, yn = 1.0 - (y + sy) / 32.0;
          double best = std::numeric_limits<double>::infinity();
          for (std::size_t t = 0; t < clip.size(); t += 3)
            best = std::min(best, ray_hit_w(&clip[t], xn, yn, 0.5));
          inside = best < 1e30;
        }
      }
      if (inside) open += buf.depth_at(x, y) == inf;
    }
  }
  EXPECT_EQ(open, 0);
}

TEST(OcclusionBuffer, HugeClipCoordinatesFillTheViewport) {
  for (const float big : {1e10f, 3e38f}) {
    // One triangle whose projection contains the whole viewport, at w = 2.
    const std::vector<glm::vec4> tri = {{-big, -big, 0, 2}, {big, -big, 0, 2}, {0, big, 0, 2}};
    OcclusionBuffer buf;
    ASSERT_EQ(buf.resize(256, 256), RasterStatus::ok);
    ASSERT_EQ(buf.begin(0.5f), RasterStatus::ok);
    ASSERT_EQ(buf.draw_clip(tri), RasterStatus::ok);
    int open = 0;
    for (int y = 0; y < 256; ++y) {
      for (int x = 0; x < 256; ++x) {
        const float d = buf.depth_at(x, y);
        open += !(d >= 2.0f && d < 2.001f);
      }
    }
    EXPECT_EQ(open, 0) << big;
    EXPECT_EQ(buf.stats().rejected, 0u);
  }
}

TEST(OcclusionBuffer, NearCrossingOccludersAreClippedNotSkipped) {
  // A floor from behind the camera to far ahead, and a wall crossing the near plane at the left.
  const glm::mat4 vp = test_view_projection();
  const std::vector<glm::vec3> p = {{-20, -1, 5}, {20, -1, 5},   {20, -1, -60}, {-20, -1, -60},
                                    {-1, -5, 2},  {-1, -5, -30}, {-1, 5, -30},  {-1, 5, 2}};
  const std::vector<std::uint32_t> idx = {0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7};
  std::vector<std::uint32_t> opp(idx.size());
  ASSERT_TRUE(build_opposite_vertices(idx, opp));
  OcclusionBuffer buf;
  ASSERT_EQ(buf.resize(60, 40), RasterStatus::ok);
  ASSERT_EQ(buf.begin(0.5f), RasterStatus::ok);
  ASSERT_EQ(buf.draw(vp, p, idx, opp), RasterStatus::ok);
  EXPECT_EQ(buf.stats().clipped, 4u);
  const int covered = expect_conservative(buf, to_clip(vp, p, idx), 0.5);
  EXPECT_GT(covered, 60 * 40 / 2);
  // The bottom-left corner sees the wall right in front of the camera.
  EXPECT_LT(buf.depth_at(0, 39), 5.0f);
}

TEST(OcclusionBuffer, KernelsGiveIdenticalBits) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const glm::mat4 vp = test_view_projection();
  std::vector<glm::vec3> p;
  std::vector<std::uint32_t> idx;
  for (int b = 0; b < 40; ++b) {
    const glm::vec3 c(u(rng) * 8.0f, u(rng) * 5.0f, -10.0f + u(rng) * 9.0f);
    const glm::vec3 e(0.2f + std::fabs(u(rng)), 0.2f + std::fabs(u(rng)), 0.2f + std::fabs(u(rng)));
    box_mesh(c - e, c + e, p, idx);
  }
  std::vector<std::uint32_t> opp(idx.size());
  ASSERT_TRUE(build_opposite_vertices(idx, opp));
  std::vector<std::vector<float>> results;
  for (SimdLevel level : {SimdLevel::scalar, SimdLevel::sse41, SimdLevel::avx2, SimdLevel::avx512}) {
    OcclusionBuffer buf;
    ASSERT_EQ(buf.resize(203, 117, level), RasterStatus::ok);
    // Each level runs its own kernel where the CPU has it (else the next narrower one).
    if (level == SimdLevel::avx512 && cpu_has_avx512()) {
      EXPECT_EQ(buf.simd(), SimdLevel::avx512);
    }
    if (level == SimdLevel::avx2 && cpu_has_avx2()) {
      EXPECT_EQ(buf.simd(), SimdLevel::avx2);
    }
    ASSERT_EQ(buf.begin(0.5f), RasterStatus::ok);
    ASSERT_EQ(buf.draw(vp, p, idx, opp), RasterStatus::ok);
    std::vector<float> d(203 * 117);
    ASSERT_TRUE(buf.read_depth(d));
    results.push_back(d);
  }
  for (std::size_t k = 1; k < results.size(); ++k) {
    EXPECT_EQ(std::memcmp(results[0].data(), results[k].data(), results[0].size() * sizeof(float)), 0) << k;
  }
  std::size_t covered = 0;
  for (float d : results[0]) covered += d != inf;
  EXPECT_GT(covered, 2000u);
}

TEST(OcclusionBuffer, RectTestsEqualAPerPixelLoop) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const glm::mat4 vp = test_view_projection();
  std::vector<glm::vec3> p;
  std::vector<std::uint32_t> idx;
  for (int b = 0; b < 12; ++b) {
    const glm::vec3 c(u(rng) * 6.0f, u(rng) * 4.0f, -8.0f + u(rng) * 4.0f);
    box_mesh(c - glm::vec3(1.5f), c + glm::vec3(1.5f), p, idx);
  }
  std::vector<std::uint32_t> opp(idx.size());
  ASSERT_TRUE(build_opposite_vertices(idx, opp));
  OcclusionBuffer buf;
  ASSERT_EQ(buf.resize(100, 70), RasterStatus::ok);
  ASSERT_EQ(buf.begin(0.5f), RasterStatus::ok);
  ASSERT_EQ(buf.draw(vp, p, idx, opp), RasterStatus::ok);
  std::uniform_int_distribution<int> px(-5, 104), py(-5, 74);
  int hidden = 0;
  for (int q = 0; q < 3000; ++q) {
    OcclusionRect r{px(rng), py(rng), 0, 0};
    r.x1 = r.x0 + q % 17, r.y1 = r.y0 + q % 13;
    const float nearest = 2.0f + std::fabs(u(rng)) * 12.0f;
    // Pixels clearly open (occluder not nearer) and not clearly hidden (nearer by less than
    // twice the buffer's margin): the buffer's count must lie between the two.
    std::uint32_t open = 0, not_hidden = 0;
    for (int y = std::max(r.y0, 0); y <= std::min(r.y1, 69); ++y) {
      for (int x = std::max(r.x0, 0); x <= std::min(r.x1, 99); ++x) {
        const double d = buf.depth_at(x, y);
        open += d >= nearest;
        not_hidden += !(d * (1.0 + 2e-5) < nearest);
      }
    }
    const std::uint32_t counted = buf.count_visible_pixels(r, nearest, 1u << 30);
    EXPECT_GE(counted, open);
    EXPECT_LE(counted, not_hidden);
    EXPECT_EQ(buf.rect_visible(r, nearest), counted > 0);
    hidden += counted == 0;
  }
  EXPECT_GT(hidden, 100);
}

// begin() empties every pixel (tiles are cleared lazily, when a frame first draws them): a frame
// after a full-screen one reads exactly as a fresh buffer drawing the same occluders.
TEST(OcclusionBuffer, BeginEmptiesEveryPixelOfTheLastFrame) {
  const glm::mat4 vp = test_view_projection();
  std::vector<glm::vec3> p;
  std::vector<std::uint32_t> idx;
  box_mesh(glm::vec3(-1.0f, -1.0f, -9.0f), glm::vec3(1.0f, 0.5f, -7.0f), p, idx);
  std::vector<std::uint32_t> opp(idx.size());
  ASSERT_TRUE(build_opposite_vertices(idx, opp));
  const std::vector<glm::vec4> screen = {{-1e4f, -1e4f, 0, 3}, {1e4f, -1e4f, 0, 3}, {0, 1e4f, 0, 3}};
  OcclusionBuffer reused, fresh;
  ASSERT_EQ(reused.resize(100, 70), RasterStatus::ok);
  ASSERT_EQ(fresh.resize(100, 70), RasterStatus::ok);
  ASSERT_EQ(reused.begin(0.5f), RasterStatus::ok);
  ASSERT_EQ(reused.draw_clip(screen), RasterStatus::ok);
  ASSERT_LT(reused.depth_at(99, 69), 3.01f) << "the full-screen frame covers the last pixel";
  ASSERT_EQ(reused.begin(0.5f), RasterStatus::ok);
  const OcclusionRect all{0, 0, 99, 69};
  EXPECT_EQ(reused.count_visible_pixels(all, 100.0f, 1u << 30), 100u * 70u);
  for (int y = 0; y < 70; ++y) {
    for (int x = 0; x < 100; ++x) ASSERT_EQ(reused.depth_at(x, y), inf) << x << "," << y;
  }
  ASSERT_EQ(fresh.begin(0.5f), RasterStatus::ok);
  ASSERT_EQ(reused.draw(vp, p, idx, opp), RasterStatus::ok);
  ASSERT_EQ(fresh.draw(vp, p, idx, opp), RasterStatus::ok);
  std::vector<float> a(100 * 70), b(100 * 70);
  ASSERT_TRUE(reused.read_depth(a));
  ASSERT_TRUE(fresh.read_depth(b));
  EXPECT_EQ(a, b);
  std::size_t covered = 0;
  for (float d : a) covered += d != inf;
  EXPECT_GT(covered, 100u);
  EXPECT_LT(covered, 100u * 70u / 2);
  EXPECT_EQ(reused.count_visible_pixels(all, 100.0f, 1u << 30),
            fresh.count_visible_pixels(all, 100.0f, 1u << 30));
  EXPECT_EQ(reused.count_visible_pixels(all, 100.0f, 1u << 30), 100u * 70u - covered);
}

TEST(OcclusionBuffer, BadInputIsRefused) {
  OcclusionBuffer buf;
  EXPECT_EQ(buf.resize(0, 10), RasterStatus::bad_argument);
  EXPECT_EQ(buf.resize(5000, 10), RasterStatus::bad_argument);
  ASSERT_EQ(buf.resize(16, 16), RasterStatus::ok);
  EXPECT_EQ(buf.begin(0.0f), RasterStatus::bad_argument);
  EXPECT_EQ(buf.begin(std::nanf("")), RasterStatus::bad_argument);
  ASSERT_EQ(buf.begin(0.5f), RasterStatus::ok);
  const std::vector<glm::vec3> p = {{-1, -1, -2}, {1, -1, -2}, {0, 1, -2}};
  glm::mat4 bad = test_view_projection();
  bad[1][2] = std::nanf("");
  EXPECT_EQ(buf.draw(bad, p, std::vector<std::uint32_t>{0, 1, 2}), RasterStatus::non_finite_input);
  EXPECT_EQ(buf.draw(test_view_projection(), p, std::vector<std::uint32_t>{0, 1}), RasterStatus::bad_index);
  EXPECT_EQ(buf.draw(test_view_projection(), p, std::vector<std::uint32_t>{0, 1, 7}), RasterStatus::ok);
  EXPECT_EQ(buf.stats().rejected, 1u);
  const std::vector<glm::vec4> nan_tri = {{0, 0, 0, 1}, {std::nanf(""), 0, 0, 1}, {0, 1, 0, 1}};
  EXPECT_EQ(buf.draw_clip(nan_tri), RasterStatus::ok);
  EXPECT_EQ(buf.stats().rejected, 2u);
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 16; ++x) EXPECT_EQ(buf.depth_at(x, y), inf);
  }
  EXPECT_TRUE(buf.rect_visible({0, 0, 15, 15}, 1.0f));
  EXPECT_FALSE(buf.rect_visible({20, 20, 30, 30}, 1.0f));  // off the buffer: nothing to see
}

TEST(OcclusionBuffer, UnionCoverageCoversADenseSphere) {
  // 6,300 triangles over about 600 pixels: no triangle (even with its neighbours) encloses a
  // pixel, but their union covers the whole disc apart from its contour.
  const glm::mat4 vp = test_view_projection();
  std::vector<glm::vec3> p;
  std::vector<std::uint32_t> idx;
  sphere_mesh({0.3f, -0.2f, -6.0f}, 1.5f, 40, 80, p, idx);
  std::vector<std::uint32_t> opp(idx.size());
  ASSERT_TRUE(build_opposite_vertices(idx, opp));
  for (std::uint32_t o : opp) ASSERT_EQ(o & opposite_inconsistent, 0u);
  const std::vector<glm::vec4> clip = to_clip(vp, p, idx);
  const auto covered = [&](OccluderCoverage coverage) {
    OcclusionBuffer buf;
    EXPECT_EQ(buf.resize(96, 64), RasterStatus::ok);
    EXPECT_EQ(buf.begin(0.5f), RasterStatus::ok);
    EXPECT_EQ(buf.draw(vp, p, idx, opp, coverage), RasterStatus::ok);
    EXPECT_EQ(buf.stats().union_draws, coverage == OccluderCoverage::triangles_only ? 0u : 1u);
    if (coverage == OccluderCoverage::automatic) {
      EXPECT_EQ(buf.stats().triangles, 0u);  // the union alone: the triangles would add nothing
    }
    return expect_conservative(buf, clip, 0.5);
  };
  // The disc's area in pixels: radius from the projected centre to the silhouette.
  const float disc = 3.14159265f * std::pow(1.5f / 6.0f / std::tan(glm::radians(30.0f)) * 32.0f, 2.0f);
  const int triangles_only = covered(OccluderCoverage::triangles_only);
  const int automatic = covered(OccluderCoverage::automatic);
  EXPECT_LT(triangles_only, 0.5f * disc);
  EXPECT_GT(automatic, 0.9f * disc);
  EXPECT_EQ(covered(OccluderCoverage::union_only), automatic);  // the triangles add nothing here
}

TEST(OcclusionBuffer, UnionCoverageIsConservativeOnFoldedHoledAndFlippedMeshes) {
  // Wavy height fields seen at grazing angles (folds: contours inside the silhouette), with holes
  // (edges without neighbours) and flipped triangles (inconsistent neighbours).
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  int union_draws = 0, union_pixels = 0;
  for (int round = 0; round < 8; ++round) {
    const glm::mat4 vp = test_view_projection() * glm::rotate(glm::mat4(1.0f), 0.3f + 0.8f * u(rng),
                                                              glm::vec3(1.0f, 0.2f * u(rng), 0.0f));
    const int n = 28;
    std::vector<glm::vec3> p;
    const float amp = 0.2f + 0.6f * u(rng), freq = 2.0f + 6.0f * u(rng);
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; j <= n; ++j) {
        const float x = -3.0f + 6.0f * static_cast<float>(j) / n,
                    z = -8.0f + 5.0f * static_cast<float>(i) / n;
        p.emplace_back(x, -1.5f + amp * std::sin(freq * x + 3.0f * u(rng) * 0.1f) * std::cos(freq * z), z);
      }
    }
    std::vector<std::uint32_t> idx;
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        const auto at = [&](int a, int b) { return static_cast<std::uint32_t>(a * (n + 1) + b); };
        if (u(rng) < 0.03f) continue;  // a hole
        if (u(rng) < 0.03f) {
          idx.insert(idx.end(), {at(i, j), at(i, j + 1), at(i + 1, j + 1)});  // flipped
        } else {
          idx.insert(idx.end(), {at(i, j), at(i + 1, j + 1), at(i, j + 1)});
        }
        idx.insert(idx.end(), {at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      }
    }
    const OcclusionBuffer buf = union_only_buffer(vp, p, idx);
    union_draws += static_cast<int>(buf.stats().union_draws);
    union_pixels += static_cast<int>(buf.stats().union_pixels);
    EXPECT_EQ(expect_conservative(buf, to_clip(vp, p, idx), 0.5), static_cast<int>(buf.stats().union_pixels));
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_EQ(union_draws, 8);     // every field lies beyond the near plane
  EXPECT_GT(union_pixels, 500);  // and covers pixels the test then checks
}

// The mesh as a triangle soup: every triangle its own three vertices (glTF meshes split vertices
// at every normal and UV seam; flat-shaded ones at every edge).
void split_every_vertex(std::vector<glm::vec3>& p, std::vector<std::uint32_t>& idx) {
  std::vector<glm::vec3> out;
  for (std::uint32_t& i : idx) {
    out.push_back(p[i]);
    i = static_cast<std::uint32_t>(out.size() - 1);
  }
  p = std::move(out);
}

TEST(OcclusionBuffer, SeamsAreWatertightOnceWelded) {
  // The two-triangle wall and the dense sphere as triangle soups: adjacency by index finds no
  // neighbour (the wall's diagonal stays open, the sphere's union is all contour); welded by
  // position it covers what the indexed meshes cover, conservatively.
  const glm::mat4 vp = test_view_projection();
  std::vector<glm::vec3> wall = {{-3, -2, -5}, {3, -2, -5}, {3, 2, -5}, {-3, 2, -5}};
  std::vector<std::uint32_t> quad = {0, 1, 2, 0, 2, 3};
  split_every_vertex(wall, quad);
  std::vector<std::uint32_t> by_index(quad.size()), welded(quad.size());
  ASSERT_TRUE(build_opposite_vertices(quad, by_index));
  ASSERT_TRUE(build_welded_opposite_vertices(wall, quad, welded));
  const auto open_pixels = [&](const std::vector<std::uint32_t>& opp) {
    OcclusionBuffer buf;
    EXPECT_EQ(buf.resize(96, 64), RasterStatus::ok);
    EXPECT_EQ(buf.begin(0.5f), RasterStatus::ok);
    EXPECT_EQ(buf.draw(vp, wall, quad, opp), RasterStatus::ok);
    expect_conservative(buf, to_clip(vp, wall, quad), 0.5);
    const glm::vec4 a = vp * glm::vec4(-3, -2, -5, 1.0f), c = vp * glm::vec4(3, 2, -5, 1.0f);
    const double x0 = (a.x / a.w + 1) * 48, x1 = (c.x / c.w + 1) * 48;
    const double y0 = (1 - c.y / c.w) * 32, y1 = (1 - a.y / a.w) * 32;
    int open = 0;
    for (int y = 0; y < 64; ++y) {
      for (int x = 0; x < 96; ++x) {
        if (x < x0 + 1 || x + 1 > x1 - 1 || y < y0 + 1 || y + 1 > y1 - 1) continue;
        open += buf.depth_at(x, y) == inf;
      }
    }
    return open;
  };
  EXPECT_GT(open_pixels(by_index), 50);
  EXPECT_EQ(open_pixels(welded), 0);

  std::vector<glm::vec3> sphere;
  std::vector<std::uint32_t> idx;
  sphere_mesh({0.3f, -0.2f, -6.0f}, 1.5f, 40, 80, sphere, idx);
  const std::vector<glm::vec3> indexed_p = sphere;
  const std::vector<std::uint32_t> indexed_idx = idx;
  split_every_vertex(sphere, idx);
  std::vector<std::uint32_t> opp(idx.size());
  ASSERT_TRUE(build_welded_opposite_vertices(sphere, idx, opp));
  for (std::uint32_t o : opp) ASSERT_EQ(o & opposite_inconsistent, 0u);
  const auto union_pixels = [&](const std::vector<glm::vec3>& p, const std::vector<std::uint32_t>& i,
                                const std::vector<std::uint32_t>& o) {
    OcclusionBuffer buf;
    EXPECT_EQ(buf.resize(96, 64), RasterStatus::ok);
    EXPECT_EQ(buf.begin(0.5f), RasterStatus::ok);
    EXPECT_EQ(buf.draw(vp, p, i, o, OccluderCoverage::union_only), RasterStatus::ok);
    return expect_conservative(buf, to_clip(vp, p, i), 0.5);
  };
  std::vector<std::uint32_t> indexed_opp(indexed_idx.size());
  ASSERT_TRUE(build_opposite_vertices(indexed_idx, indexed_opp));
  const int indexed = union_pixels(indexed_p, indexed_idx, indexed_opp);
  EXPECT_GT(indexed, 300);
  EXPECT_EQ(union_pixels(sphere, idx, opp), indexed);
  ASSERT_TRUE(build_opposite_vertices(idx, opp));
  EXPECT_EQ(union_pixels(sphere, idx, opp), 0) << "a soup's union by index is all contour";
}

TEST(OcclusionBuffer, UnionCoverageNeedsTheDrawBeyondTheNearPlane) {
  // One vertex in front of the near plane: the draw keeps the per-triangle rules only.
  const glm::mat4 vp = test_view_projection();
  std::vector<glm::vec3> p;
  std::vector<std::uint32_t> idx;
  sphere_mesh({0.0f, 0.0f, -2.0f}, 1.7f, 16, 32, p, idx);
  const OcclusionBuffer buf = union_only_buffer(vp, p, idx);
  EXPECT_EQ(buf.stats().union_draws, 0u);
  expect_conservative(buf, to_clip(vp, p, idx), 0.5);
}

TEST(OcclusionBuffer, LargeWorldCoordinatesAreConservativeAgainstExactGeometry) {
  // Boxes and loose triangles (some crossing the near plane) a million units from the origin,
  // checked against the exact (double) clip coordinates of the same float inputs, not against
  // a float transform that would share the buffer's rounding.
  std::mt19937 rng(11);
  for (int round = 0; round < 6; ++round) {
    const glm::vec3 eye(1.0e6f + 37.0f * static_cast<float>(round), 250.0f, -2.0e6f);
    const glm::mat4 vp = view_projection_at(eye);
    std::vector<glm::vec3> p;
    std::vector<std::uint32_t> idx;
    random_soup(rng, eye, p, idx);
    OcclusionBuffer buf;
    draw_with_neighbours(buf, vp, p, idx, 96, 64, 0.05f);
    const int covered = expect_conservative(buf, to_clip_exact(vp, p, idx), 0.05);
    EXPECT_GT(covered, 400) << "round " << round;
  }
}

TEST(OcclusionBuffer, ProjectedBoxRectangleHoldsTheExactProjection) {
  // The rectangle has no pixel of margin: it must still hold the pixel of every exact corner,
  // and the nearest depth must not exceed the exact nearest corner's.
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const int W = 320, H = 180;
  int checked = 0;
  for (int round = 0; round < 2000; ++round) {
    const float offset = round % 2 == 0 ? 0.0f : 3.0e5f;
    const glm::vec3 eye(offset + u(rng) * 10.0f, u(rng) * 10.0f, offset * 0.5f);
    const glm::mat4 vp = view_projection_at(eye);
    const glm::vec3 c = eye + glm::vec3(u(rng) * 8.0f, u(rng) * 5.0f, -8.0f + u(rng) * 7.9f);
    const glm::vec3 e(std::fabs(u(rng)) * 2.0f + 1e-3f, std::fabs(u(rng)) * 2.0f + 1e-3f,
                      std::fabs(u(rng)) * 2.0f + 1e-3f);
    const Aabb box{c - e, c + e};
    const ProjectedBox r = project_box(vp, box, 0.05f, W, H, OcclusionProjection::perspective);
    double nearest = std::numeric_limits<double>::infinity();
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    bool behind = false;
    for (int i = 0; i < 8; ++i) {
      const glm::dvec3 corner((i & 1) ? box.max.x : box.min.x, (i & 2) ? box.max.y : box.min.y,
                              (i & 4) ? box.max.z : box.min.z);
      const glm::dvec4 q = glm::dmat4(vp) * glm::dvec4(corner, 1.0);
      behind |= !(q.w > 0.05);
      nearest = std::min(nearest, q.w);
      const double sx = (q.x / q.w + 1.0) * 0.5 * W, sy = (1.0 - q.y / q.w) * 0.5 * H;
      x0 = std::min(x0, sx), x1 = std::max(x1, sx), y0 = std::min(y0, sy), y1 = std::max(y1, sy);
    }
    if (behind) {
      EXPECT_TRUE(r.crosses_near) << "round " << round;
      continue;
    }
    if (r.crosses_near || r.offscreen) continue;
    ++checked;
    EXPECT_LE(static_cast<double>(r.nearest), nearest) << "round " << round;
    const auto pixel = [](double v, int limit) {
      return static_cast<int>(std::floor(std::clamp(v, 0.0, limit - 1.0)));
    };
    EXPECT_LE(r.rect.x0, pixel(x0, W)) << "round " << round;
    EXPECT_GE(r.rect.x1, pixel(x1, W)) << "round " << round;
    EXPECT_LE(r.rect.y0, pixel(y0, H)) << "round " << round;
    EXPECT_GE(r.rect.y1, pixel(y1, H)) << "round " << round;
    // And no wider than the touched pixels plus one on each side for the 1e-6 slack.
    EXPECT_GE(r.rect.x0, pixel(x0, W) - 1) << "round " << round;
    EXPECT_LE(r.rect.x1, pixel(x1, W) + 1) << "round " << round;
  }
  EXPECT_GT(checked, 1000);
}

TEST(OppositeVertices, ManifoldNonManifoldAndSizes) {
  // Two triangles sharing edge 0-2, plus a third on the same edge (non-manifold) in the second set.
  const std::vector<std::uint32_t> two = {0, 1, 2, 0, 2, 3};
  std::vector<std::uint32_t> opp(6);
  ASSERT_TRUE(build_opposite_vertices(two, opp));
  EXPECT_EQ(opp[2], 3u);  // edge 2 of triangle 0 is 2-0: the other triangle's third vertex is 3
  EXPECT_EQ(opp[3], 1u);  // edge 0 of triangle 1 is 0-2
  EXPECT_EQ(opp[0], no_opposite_vertex);
  const std::vector<std::uint32_t> three = {0, 1, 2, 0, 2, 3, 2, 0, 4};
  std::vector<std::uint32_t> opp3(9);
  ASSERT_TRUE(build_opposite_vertices(three, opp3));
  EXPECT_EQ(opp3[2], no_opposite_vertex);
  EXPECT_EQ(opp3[3], no_opposite_vertex);
  std::vector<std::uint32_t> short_out(5);
  EXPECT_FALSE(build_opposite_vertices(two, short_out));
  // `two` is consistently oriented (0 -> 2 and 2 -> 0): no flag. Flipping the second triangle
  // makes both traverse 2 -> 0: flagged as inconsistent.
  const std::vector<std::uint32_t> flipped = {0, 1, 2, 2, 0, 3};
  ASSERT_TRUE(build_opposite_vertices(flipped, opp));
  EXPECT_EQ(opp[2], 3u | opposite_inconsistent);
  EXPECT_EQ(opp[3], 1u | opposite_inconsistent);
  EXPECT_EQ(opp[0], no_opposite_vertex);
}

TEST(OppositeVertices, WeldedByPosition) {
  // A quad whose triangles have their own vertices, listed out of order: A (2, 4), B (3), C (1,
  // 5), D (0); triangles A B C and A C D. By index no edge is shared; welded, edge C-A of the
  // first meets edge A-C of the second, and each entry names a vertex at the other's third
  // position (D is vertex 0, B vertex 3: not the corners' numbers).
  const std::vector<glm::vec3> p = {{0, 1, 0}, {1, 1, 0}, {0, 0, 0}, {1, 0, 0}, {0, 0, 0}, {1, 1, 0}};
  const std::vector<std::uint32_t> idx = {2, 3, 1, 4, 5, 0};
  std::vector<std::uint32_t> opp(6);
  ASSERT_TRUE(build_opposite_vertices(idx, opp));
  for (std::uint32_t o : opp) EXPECT_EQ(o, no_opposite_vertex);
  ASSERT_TRUE(build_welded_opposite_vertices(p, idx, opp));
  EXPECT_EQ(opp[2], 0u);
  EXPECT_EQ(opp[3], 3u);
  EXPECT_EQ(opp[0], no_opposite_vertex);
  EXPECT_EQ(opp[4], no_opposite_vertex);
  // The second triangle flipped (A D C... as C A D): both traverse the shared edge C -> A.
  const std::vector<std::uint32_t> flipped = {2, 3, 1, 5, 4, 0};
  ASSERT_TRUE(build_welded_opposite_vertices(p, flipped, opp));
  EXPECT_EQ(opp[2], 0u | opposite_inconsistent);
  EXPECT_EQ(opp[3], 3u | opposite_inconsistent);
  // Bad sizes and an index outside the positions: refused, nothing written.
  std::vector<std::uint32_t> short_out(5, 7u);
  EXPECT_FALSE(build_welded_opposite_vertices(p, idx, short_out));
  const std::vector<std::uint32_t> bad = {0, 1, 6};
  std::vector<std::uint32_t> out3(3, 7u);
  EXPECT_FALSE(build_welded_opposite_vertices(p, bad, out3));
  for (std::uint32_t o : out3) EXPECT_EQ(o, 7u);
}

}  // namespace
}  // namespace cullkit
