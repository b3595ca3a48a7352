// Depth-only rasterizer: watertightness, backface culling, clipping, SIMD == scalar, thread-count
// independence, bad input.
#include <cullkit/raster/depth_rasterizer.hpp>
#include <cullkit/scene/cpu_features.hpp>

#include <gtest/gtest.h>

#include "raster_test_util.hpp"
#include "test_data.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
#include <random>

namespace cullkit {
namespace {

std::vector<SimdLevel> available_levels() {
  std::vector<SimdLevel> l{SimdLevel::scalar};
  if (cpu_has_sse41()) l.push_back(SimdLevel::sse41);
  if (cpu_has_avx2()) l.push_back(SimdLevel::avx2);
  return l;
}

std::vector<glm::vec4> random_soup(std::size_t n, float size, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> c(-1.0f, 1.0f), d(-size, size), w(1.0f, 10.0f), z(-0.95f, 0.95f);
  std::vector<glm::vec4> out;
  for (std::size_t i = 0; i < n; ++i) {
    const float cx = c(rng), cy = c(rng);
    for (int k = 0; k < 3; ++k) {
      const float ww = w(rng);
      out.emplace_back(std::clamp(cx + d(rng), -1.0f, 1.0f) * ww, std::clamp(cy + d(rng), -1.0f, 1.0f) * ww,
                       z(rng) * ww, ww);
    }
  }
  return out;
}

TEST(DepthRasterizer, JitteredGridCoversEveryPixelExactlyOnce) {
  DepthRasterizer r;
  const int w = 173, h = 97;  // not multiples of 8 or 64: exercises border blocks
  for (std::uint32_t seed = 1; seed <= 6; ++seed) {
    const auto tris = test::jittered_grid(37, 23, 1.3f, 0.2f, seed);
    for (SimdLevel level : available_levels()) {
      std::vector<std::uint32_t> counts(w * h, 0);
      DepthRasterOptions o;
      o.simd = level;
      ASSERT_EQ(r.count_coverage(tris, counts, w, h, o), RasterStatus::ok);
      for (int i = 0; i < w * h; ++i)
        ASSERT_EQ(counts[i], 1u) << "pixel " << i % w << "," << i / w << " seed " << seed;
    }
  }
}

TEST(DepthRasterizer, GridWithVerticesOnPixelCentresAndEdges) {
  // Cell size 2 pixels with vertices on pixel corners and centres: many samples lie exactly on
  // edges and vertices, where only the top-left rule decides.
  const int w = 64, h = 48;
  for (float offset : {0.0f, 0.5f}) {
    std::vector<glm::vec4> tris;
    auto ndc = [&](float px, float py) {
      return glm::vec4(2.0f * px / w - 1.0f, 1.0f - 2.0f * py / h, 0.0f, 1.0f);
    };
    for (int j = -1; j < h / 2 + 1; ++j) {
      for (int i = -1; i < w / 2 + 1; ++i) {
        const float x0 = 2.0f * i + offset, y0 = 2.0f * j + offset;
        const glm::vec4 a = ndc(x0, y0), b = ndc(x0 + 2, y0), c = ndc(x0 + 2, y0 + 2), d = ndc(x0, y0 + 2);
        tris.insert(tris.end(), {a, d, c, a, c, b});
      }
    }
    DepthRasterizer r;
    std::vector<std::uint32_t> counts(w * h, 0);
    ASSERT_EQ(r.count_coverage(tris, counts, w, h, {}), RasterStatus::ok);
    for (int i = 0; i < w * h; ++i) ASSERT_EQ(counts[i], 1u) << i % w << "," << i / w << " offset " << offset;
  }
}

TEST(DepthRasterizer, ClosedSphereAroundCameraCoversOnce) {
  std::vector<glm::vec3> pos;
  std::vector<std::uint32_t> idx;
  test::icosphere(3, pos, idx);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> jit(0.9f, 1.1f);
  for (auto& p : pos) p *= 5.0f * jit(rng);
  Camera cam = Camera::look_at({0.3f, -0.2f, 0.1f}, {1, 0.5f, -3}, {0, 1, 0});
  cam.set_perspective(1.9f, 1.5f, 0.1f, 100.0f);
  std::vector<glm::vec4> clip;
  for (auto i : idx) clip.push_back(cam.view_projection() * glm::vec4(pos[i], 1.0f));
  DepthRasterizer r;
  const int w = 150, h = 100;
  for (SimdLevel level : available_levels()) {
    std::vector<std::uint32_t> counts(w * h, 0);
    DepthRasterOptions o;
    o.simd = level;
    ASSERT_EQ(r.count_coverage(clip, counts, w, h, o), RasterStatus::ok);
    for (int i = 0; i < w * h; ++i) ASSERT_EQ(counts[i], 1u) << i % w << "," << i / w;
  }
}

TEST(DepthRasterizer, ClosedMeshFrontAndBackCoverSilhouetteOnceEach) {
  std::vector<glm::vec3> pos;
  std::vector<std::uint32_t> idx;
  test::icosphere(2, pos, idx);
  Camera cam = Camera::look_at({0.2f, 0.1f, 3.0f}, {0, 0, 0}, {0, 1, 0});
  cam.set_perspective(0.9f, 1.0f, 0.1f, 100.0f);
  std::vector<glm::vec4> clip;
  for (auto i : idx) clip.push_back(cam.view_projection() * glm::vec4(pos[i], 1.0f));
  const int w = 128, h = 128;
  DepthRasterizer r;
  std::vector<std::uint32_t> all(w * h, 0), back(w * h, 0), front(w * h, 0);
  DepthRasterOptions o;
  ASSERT_EQ(r.count_coverage(clip, all, w, h, o), RasterStatus::ok);
  o.cull = CullMode::back;
  ASSERT_EQ(r.count_coverage(clip, back, w, h, o), RasterStatus::ok);
  o.cull = CullMode::front;
  ASSERT_EQ(r.count_coverage(clip, front, w, h, o), RasterStatus::ok);
  int covered = 0;
  for (int i = 0; i < w * h; ++i) {
    ASSERT_TRUE(all[i] == 0 || all[i] == 2) << i;
    ASSERT_EQ(back[i] * 2, all[i]) << i;
    ASSERT_EQ(front[i], back[i]) << i;
    covered += back[i];
  }
  EXPECT_GT(covered, w * h / 4);
}

TEST(DepthRasterizer, SimdMatchesScalarBitExactly) {
  const int n = 20000 / test::sanitizer_divisor();
  for (auto [size, count] : {std::pair{0.01f, n}, std::pair{0.05f, n / 4}, std::pair{0.4f, n / 40}}) {
    auto tris = random_soup(std::size_t(count), size, 11);
    // Triangles reaching past the screen and behind the camera too.
    auto big = random_soup(50, 3.0f, 12);
    tris.insert(tris.end(), big.begin(), big.end());
    for (DepthCompare cmp : {DepthCompare::less, DepthCompare::greater_equal, DepthCompare::always}) {
      for (auto [w, h] : {std::pair{512, 256}, std::pair{203, 117}}) {
        std::vector<float> ref(w * h, cmp == DepthCompare::greater_equal ? -1.0f : 1.0f);
        DepthRasterizer r;
        DepthRasterOptions o;
        o.compare = cmp;
        o.simd = SimdLevel::scalar;
        std::vector<float> init = ref;
        ASSERT_EQ(r.render(tris, ref, w, h, o), RasterStatus::ok);
        for (SimdLevel level : available_levels()) {
          std::vector<float> got = init;
          o.simd = level;
          ASSERT_EQ(r.render(tris, got, w, h, o), RasterStatus::ok);
          ASSERT_EQ(std::memcmp(got.data(), ref.data(), ref.size() * sizeof(float)), 0)
              << "level " << int(level);
        }
        int written = 0;
        for (std::size_t i = 0; i < ref.size(); ++i) written += ref[i] != init[i];
        EXPECT_GT(written, 0);
      }
    }
  }
}

TEST(DepthRasterizer, ImageDoesNotDependOnThreadCount) {
  const auto tris = random_soup(30000 / std::size_t(test::sanitizer_divisor()), 0.08f, 5);
  const int w = 640, h = 360;
  std::vector<float> ref(w * h, 1.0f);
  DepthRasterizer r;
  DepthRasterOptions o;
  o.threads = 1;
  o.compare = DepthCompare::less_equal;  // ties resolved by submission order
  ASSERT_EQ(r.render(tris, ref, w, h, o), RasterStatus::ok);
  for (int threads : {2, 3, 0}) {
    std::vector<float> got(w * h, 1.0f);
    o.threads = threads;
    ASSERT_EQ(r.render(tris, got, w, h, o), RasterStatus::ok);
    ASSERT_EQ(std::memcmp(got.data(), ref.data(), ref.size() * sizeof(float)), 0) << threads;
  }
}

TEST(DepthRasterizer, DepthIsThePlaneThroughTheVertices) {
  // One triangle with known depth: z_ndc is affine in screen space.
  const int w = 64, h = 64;
  std::vector<glm::vec4> tri = {
      {-0.9f, -0.9f, -0.5f, 1}, {0.9f * 2, -0.9f * 2, 0.5f * 2, 2}, {-0.9f, 0.9f, 0.0f, 1}};
  std::vector<float> depth(w * h, 1.0f);
  DepthRasterizer r;
  ASSERT_EQ(r.render(tri, depth, w, h, {}), RasterStatus::ok);
  // Plane from the NDC vertices.
  const glm::vec3 p0(-0.9f, -0.9f, -0.5f), p1(0.9f, -0.9f, 0.5f), p2(-0.9f, 0.9f, 0.0f);
  const glm::vec3 n = glm::cross(p1 - p0, p2 - p0);
  int inside = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float d = depth[y * w + x];
      if (d == 1.0f) continue;
      ++inside;
      const float nx = 2.0f * (x + 0.5f) / w - 1.0f, ny = 1.0f - 2.0f * (y + 0.5f) / h;
      const float z = p0.z - (n.x * (nx - p0.x) + n.y * (ny - p0.y)) / n.z;
      EXPECT_NEAR(d, z, 1e-4f);  // vertices snap to 1/256 pixel
    }
  }
  EXPECT_GT(inside, w * h / 3);
}

TEST(DepthRasterizer, DepthTestKeepsNearest) {
  const int w = 32, h = 32;
  const std::vector<glm::vec4> quad_far = {{-1, -1, 0.5f, 1}, {1, -1, 0.5f, 1}, {1, 1, 0.5f, 1},
                                           {-1, -1, 0.5f, 1}, {1, 1, 0.5f, 1},  {-1, 1, 0.5f, 1}};
  std::vector<glm::vec4> quad_near = quad_far;
  for (auto& v : quad_near) v.z = -0.5f;
  std::vector<glm::vec4> both = quad_near;
  both.insert(both.end(), quad_far.begin(), quad_far.end());
  std::vector<float> depth(w * h, 1.0f);
  DepthRasterizer r;
  ASSERT_EQ(r.render(both, depth, w, h, {}), RasterStatus::ok);
  for (float d : depth) ASSERT_EQ(d, -0.5f);
  DepthRasterOptions o;
  o.compare = DepthCompare::greater;
  std::fill(depth.begin(), depth.end(), -1.0f);
  ASSERT_EQ(r.render(both, depth, w, h, o), RasterStatus::ok);
  for (float d : depth) ASSERT_EQ(d, 0.5f);
}

TEST(DepthRasterizer, TrianglesBehindTheCameraAreRejectedAndCrossingOnesClipped) {
  const int w = 64, h = 64;
  Camera cam;  // at the origin looking down -z, near 0.1
  cam.set_perspective(1.5707963f, 1.0f, 0.1f, 100.0f);
  // Entirely behind the eye: nothing drawn (a naive divide by negative w would draw it mirrored).
  std::vector<glm::vec3> behind = {{-1, -1, 2}, {1, -1, 2}, {0, 1, 2}};
  std::vector<glm::vec4> clip(3);
  ASSERT_EQ(transform_to_clip(behind, cam.view_projection(), clip), RasterStatus::ok);
  std::vector<float> depth(w * h, 1.0f);
  DepthRasterizer r;
  ASSERT_EQ(r.render(clip, depth, w, h, {}), RasterStatus::ok);
  for (float d : depth) ASSERT_EQ(d, 1.0f);
  // A floor triangle under the camera from behind to far in front: drawn only in the lower half.
  std::vector<glm::vec3> floor_tri = {{-50, -1, 5}, {50, -1, 5}, {0, -1, -50}};
  ASSERT_EQ(transform_to_clip(floor_tri, cam.view_projection(), clip), RasterStatus::ok);
  ASSERT_EQ(r.render(clip, depth, w, h, {}), RasterStatus::ok);
  EXPECT_EQ(r.stats().clipped, 1u);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float d = depth[y * w + x];
      if (y < h / 2) {
        EXPECT_EQ(d, 1.0f);
      } else if (y > h / 2 + 1 && std::abs(x - w / 2) < 10) {
        ASSERT_LT(d, 1.0f) << x << "," << y;
        EXPECT_GE(d, -1.0f);
        // View depth of the floor at this pixel: y_view = -1 => depth = 1 / |ndc_y| (fov 90).
        const float ndc_y = 1.0f - 2.0f * (y + 0.5f) / h;
        EXPECT_NEAR(cam.view_depth_from_ndc(d), -1.0f / ndc_y, 1e-3f * (-1.0f / ndc_y));
      }
    }
}

TEST(DepthRasterizer, HugeTrianglesBeyondTheGuardBandStayWatertight) {
  // Two triangles of a quad reaching 1e5 x the screen: clipped against the guard band.
  const float e = 1e5f;
  const std::vector<glm::vec4> quad = {{-e, -e, 0, 1}, {e, -e, 0, 1}, {e, e, 0, 1},
                                       {-e, -e, 0, 1}, {e, e, 0, 1},  {-e, e, 0, 1}};
  const int w = 100, h = 80;
  std::vector<std::uint32_t> counts(w * h, 0);
  DepthRasterizer r;
  ASSERT_EQ(r.count_coverage(quad, counts, w, h, {}), RasterStatus::ok);
  for (auto c : counts) ASSERT_EQ(c, 1u);
}

TEST(DepthRasterizer, RejectsBadInput) {
  DepthRasterizer r;
  std::vector<float> depth(16 * 16, 1.0f);
  std::vector<glm::vec4> tri = {{0, 0, 0, 1}, {1, 0, 0, 1}, {0, 1, 0, 1}};
  EXPECT_EQ(r.render(tri, depth, 16, 15, {}), RasterStatus::size_mismatch);
  EXPECT_EQ(r.render(tri, depth, 0, 16, {}), RasterStatus::bad_argument);
  std::vector<glm::vec4> two(2);
  EXPECT_EQ(r.render(two, depth, 16, 16, {}), RasterStatus::bad_index);
  tri[1].x = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(r.render(tri, depth, 16, 16, {}), RasterStatus::non_finite_input);
  for (float d : depth) EXPECT_EQ(d, 1.0f);
  tri[1].x = 1.0f;
  const std::vector<std::uint32_t> idx = {0, 1, 3};
  ASSERT_EQ(r.begin(depth, 16, 16, {}), RasterStatus::ok);
  EXPECT_EQ(r.add(tri, idx), RasterStatus::bad_index);
  EXPECT_EQ(r.end(), RasterStatus::ok);
  EXPECT_EQ(r.end(), RasterStatus::not_in_frame);
  // Degenerate clip coordinates (w = 0 on every plane) are dropped, not divided by zero.
  const std::vector<glm::vec4> degenerate = {{0, 0, 0, 0}, {1, 0, 0, 1}, {0, 1, 0, 1},
                                             {0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}};
  EXPECT_EQ(r.render(degenerate, depth, 16, 16, {}), RasterStatus::ok);
  std::vector<glm::vec4> out(2);
  std::vector<glm::vec3> pts(3);
  EXPECT_EQ(transform_to_clip(pts, glm::mat4(1.0f), out), RasterStatus::size_mismatch);
}

}  // namespace
}  // namespace cullkit

namespace cullkit {
namespace {

TEST(DepthRasterizer, ReportsTheKernelItRuns) {
  // No 16-lane depth kernel: an AVX-512 request runs (and is reported as) the AVX2 kernel.
  for (SimdLevel s :
       {SimdLevel::scalar, SimdLevel::sse41, SimdLevel::avx2, SimdLevel::avx512, SimdLevel::best}) {
    const SimdLevel used = depth_raster_simd_level(s);
    EXPECT_NE(used, SimdLevel::avx512);
    EXPECT_NE(used, SimdLevel::best);
    const SimdLevel resolved = resolve_simd_level(s);
    EXPECT_EQ(used, resolved == SimdLevel::avx512 ? SimdLevel::avx2 : resolved);
  }
}

}  // namespace
}  // namespace cullkit
