// Shaded renderer's SIMD path (AVX2 4-sample coverage, 8-lane lighting) against the scalar
// per-sample reference (RendererOptions::simd = scalar): depth bit-identical, colour within
// 2/255 per channel (the SIMD lighting's pow and normalisation round differently), no gap in a
// shared-edge mesh, and the same image with 1 and 2 threads over several front-end chunks.
#include <cullkit/raster/renderer.hpp>
#include <cullkit/scene/cpu_features.hpp>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "raster_test_util.hpp"

#include <cstdlib>
#include <cstring>
#include <random>

namespace cullkit {
namespace {

// Per-channel colour tolerance of the SIMD shading against the reference, in 8-bit steps.
constexpr int kColourTolerance = 2;

// Many overlapping lit spheres (every shading model, both Phong variants' inputs, a spot and a
// point light, depth cueing, one x-ray draw, a box of lines): more than one front-end chunk.
void draw_spheres(Renderer& r, Framebuffer& fb, bool blinn) {
  std::vector<glm::vec3> pos;
  std::vector<std::uint32_t> idx;
  test::icosphere(4, pos, idx);  // 5120 triangles
  const Light lights[2] = {{Light::Kind::point, {3, 3, 3}, {0, -1, 0}, {1, 1, 1}, 1, 0.05f, 0.01f},
                           {Light::Kind::spot, {0, 4, 0}, {0, -1, 0}, {0.5f, 0.5f, 1}, 1, 0, 0, 4, 0.7f}};
  Lighting lighting;
  lighting.lights = lights;
  lighting.blinn = blinn;
  lighting.depth_cue = {true, {0.5f, 0.5f, 0.6f}, 2.0f, 30.0f, 0.2f};
  Camera cam = Camera::look_at({0, 1, 8}, {0, 0, 0}, {0, 1, 0});
  cam.set_perspective(0.9f, float(fb.width()) / float(fb.height()), 0.1f, 50.0f);
  fb.clear_color({0.1f, 0.1f, 0.12f, 1});
  fb.clear_depth(1.0f);
  ASSERT_EQ(r.begin(fb, cam, lighting), RasterStatus::ok);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-3, 3);
  for (int i = 0; i < 10; ++i) {
    DrawOptions o;
    o.model = glm::translate(glm::mat4(1.0f), glm::vec3(u(rng), u(rng) * 0.5f, u(rng) - 2.0f));
    o.model = glm::scale(o.model, glm::vec3(0.6f + 0.1f * float(i % 4)));
    o.shading = i < 6 ? ShadingModel::phong : ShadingModel(i % 4);
    o.xray = i == 9;
    o.material.diffuse = glm::vec3(0.2f + 0.08f * float(i), 0.5f, 0.9f - 0.07f * float(i));
    o.material.shininess = 8.0f + 6.0f * float(i);
    ASSERT_EQ(r.draw({pos, pos, idx}, o), RasterStatus::ok);
  }
  ASSERT_EQ(r.draw_box({-1, -1, -1}, {1, 1, 1}, glm::mat4(1.0f), {}), RasterStatus::ok);
  ASSERT_EQ(r.end(), RasterStatus::ok);
}

TEST(RendererSimd, MatchesTheScalarReference) {
  if (!cpu_has_avx2()) GTEST_SKIP() << "no AVX2: the renderer runs the scalar reference only";
  for (bool blinn : {true, false}) {
    Framebuffer ref(320, 200), fb(320, 200);
    Renderer scalar({4, 1, SimdLevel::scalar}), simd({4, 1, SimdLevel::best});
    draw_spheres(scalar, ref, blinn);
    draw_spheres(simd, fb, blinn);
    ASSERT_EQ(std::memcmp(fb.depth().data(), ref.depth().data(), ref.depth().size() * 4), 0);
    int worst = 0, differing = 0, lit = 0;
    for (std::size_t i = 0; i < ref.color().size(); ++i) {
      const int d = std::abs(int(fb.color()[i]) - int(ref.color()[i]));
      worst = std::max(worst, d);
      differing += d != 0;
      lit += ref.depth()[i / 4] < 1.0f;
    }
    EXPECT_LE(worst, kColourTolerance) << "blinn " << blinn;
    EXPECT_GT(lit, 20000);  // the spheres cover a good part of the picture
    EXPECT_LT(differing, int(ref.color().size() / 50)) << "most samples round the same way";
  }
}

TEST(RendererSimd, SharedEdgeMeshLeavesNoGap) {
  // An opaque jittered grid over the whole view: every sample is covered (coverage equal to the
  // reference's, which AdditiveCoverageCountsEveryPixelOnce shows is exactly once).
  const auto clip = test::jittered_grid(37, 23, 1.2f, 0.2f, 11, false);
  std::vector<glm::vec3> tris;
  for (const auto& v : clip) tris.emplace_back(v.x, v.y, 0.0f);
  Camera cam = Camera::look_at({0, 0, 10}, {0, 0, 0}, {0, 1, 0});
  cam.set_orthographic(-1, 1, -1, 1, 0.5f, 20.0f);
  for (SimdLevel level : {SimdLevel::best, SimdLevel::scalar}) {
    Framebuffer fb(203, 131);
    fb.clear_color({0, 0, 0, 1});
    fb.clear_depth(1.0f);
    Renderer r({4, 0, level});
    ASSERT_EQ(r.begin(fb, cam, {}), RasterStatus::ok);
    DrawOptions o;
    o.cull = CullMode::none;
    o.shading = ShadingModel::unlit;
    o.color_override = glm::vec4(1, 1, 1, 1);
    ASSERT_EQ(r.draw({tris, {}, {}}, o), RasterStatus::ok);
    ASSERT_EQ(r.end(), RasterStatus::ok);
    for (int y = 0; y < fb.height(); ++y)
      for (int x = 0; x < fb.width(); ++x) ASSERT_EQ(fb.pixel(x, y), 0xffffffffu) << x << "," << y;
  }
}

TEST(RendererSimd, ImageDoesNotDependOnThreadCount) {
  Framebuffer one(320, 200), two(320, 200);
  Renderer r1({4, 1}), r2({4, 2});
  draw_spheres(r1, one, true);
  draw_spheres(r2, two, true);
  EXPECT_GT(r1.stats().drawn, 4096u * 2u);  // several front-end chunks
  ASSERT_EQ(std::memcmp(one.color().data(), two.color().data(), one.color().size()), 0);
  ASSERT_EQ(std::memcmp(one.depth().data(), two.depth().data(), one.depth().size() * 4), 0);
  EXPECT_EQ(r1.stats().drawn, r2.stats().drawn);
  EXPECT_EQ(r1.stats().culled, r2.stats().culled);
}

}  // namespace
}  // namespace cullkit
