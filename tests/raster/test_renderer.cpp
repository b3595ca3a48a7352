// Shaded renderer: watertight coverage (additive counting) with and without 4x AA, thread-count
// independence, colour override, x-ray blending, lighting terms, depth cueing, AA edges, PNG.
#include <cullkit/raster/renderer.hpp>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "raster_test_util.hpp"
#include "test_data.hpp"

#include <cstring>
#include <filesystem>
#include <random>

namespace cullkit {
namespace {

// Camera whose clip space is the world box [-1, 1]^2 x z in [-10, 10] (orthographic, no w).
Camera ndc_camera() {
  Camera c = Camera::look_at({0, 0, 10}, {0, 0, 0}, {0, 1, 0});
  c.set_orthographic(-1, 1, -1, 1, 0.5f, 20.0f);
  return c;
}

std::vector<glm::vec3> grid_world(int nx, int ny, std::uint32_t seed) {
  const auto clip = test::jittered_grid(nx, ny, 1.2f, 0.2f, seed, false);
  std::vector<glm::vec3> out;
  for (const auto& v : clip) out.emplace_back(v.x, v.y, 0.0f);
  return out;
}

TEST(Renderer, AdditiveCoverageCountsEveryPixelOnce) {
  for (int samples : {1, 4}) {
    Renderer r({samples, 0});
    Framebuffer fb(97, 61);
    fb.clear_color({0, 0, 0, 0});
    ASSERT_EQ(r.begin(fb, ndc_camera(), {}), RasterStatus::ok);
    DrawOptions o;
    o.cull = CullMode::none;
    o.additive = true;
    o.shading = ShadingModel::unlit;
    o.color_override = glm::vec4(10.0f / 255.0f, 0, 0, 1);
    const auto tris = grid_world(19, 13, 3);
    ASSERT_EQ(r.draw({tris, {}, {}}, o), RasterStatus::ok);
    ASSERT_EQ(r.end(), RasterStatus::ok);
    for (int y = 0; y < fb.height(); ++y)
      for (int x = 0; x < fb.width(); ++x)
        ASSERT_EQ(fb.pixel(x, y) & 0xff, 10u) << x << "," << y << " s" << samples;
  }
}

void draw_test_scene(Renderer& r, Framebuffer& fb, const Camera& cam) {
  std::vector<glm::vec3> pos;
  std::vector<std::uint32_t> idx;
  test::icosphere(2, pos, idx);
  std::vector<glm::vec3> normals = pos;
  const Light lights[2] = {{Light::Kind::point, {3, 3, 3}, {0, -1, 0}, {1, 1, 1}, 1, 0.05f, 0.01f},
                           {Light::Kind::spot, {0, 4, 0}, {0, -1, 0}, {0.5f, 0.5f, 1}, 1, 0, 0, 4, 0.7f}};
  Lighting lighting;
  lighting.lights = lights;
  ASSERT_EQ(r.begin(fb, cam, lighting), RasterStatus::ok);
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-3, 3);
  for (int i = 0; i < 12; ++i) {
    DrawOptions o;
    o.model = glm::mat4(1.0f);
    o.model[3] = glm::vec4(u(rng), u(rng) * 0.5f, u(rng) - 2.0f, 1.0f);
    o.shading = ShadingModel(i % 4);
    o.xray = i % 5 == 0;
    if (i % 3 == 0) o.color_override = glm::vec4(1, 0.2f, 0.1f, 1);
    ASSERT_EQ(r.draw({pos, normals, idx}, o), RasterStatus::ok);
  }
  ASSERT_EQ(r.draw_box({-1, -1, -1}, {1, 1, 1}, glm::mat4(1.0f), {}), RasterStatus::ok);
  ASSERT_EQ(r.end(), RasterStatus::ok);
}

TEST(Renderer, ImageDoesNotDependOnThreadCount) {
  Camera cam = Camera::look_at({0, 1, 8}, {0, 0, 0}, {0, 1, 0});
  cam.set_perspective(0.9f, 1.5f, 0.1f, 50.0f);
  for (int samples : {1, 4}) {
    Framebuffer ref(240, 160);
    ref.clear_color({0.1f, 0.1f, 0.1f, 1});
    ref.clear_depth(1.0f);
    Renderer r1({samples, 1});
    draw_test_scene(r1, ref, cam);
    for (int threads : {2, 0}) {
      Framebuffer fb(240, 160);
      fb.clear_color({0.1f, 0.1f, 0.1f, 1});
      fb.clear_depth(1.0f);
      Renderer r({samples, threads});
      draw_test_scene(r, fb, cam);
      ASSERT_EQ(std::memcmp(fb.color().data(), ref.color().data(), ref.color().size()), 0);
      ASSERT_EQ(std::memcmp(fb.depth().data(), ref.depth().data(), ref.depth().size() * 4), 0);
    }
  }
}

TEST(Renderer, OverrideXrayAndLighting) {
  std::vector<glm::vec3> pos;
  std::vector<std::uint32_t> idx;
  test::icosphere(3, pos, idx);
  Camera cam = Camera::look_at({0, 0, 4}, {0, 0, 0}, {0, 1, 0});
  cam.set_perspective(0.8f, 1.0f, 0.1f, 50.0f);
  const Light light{Light::Kind::point, {0, 0, 4}, {0, 0, -1}, {1, 1, 1}};
  Lighting lighting;
  lighting.ambient_light = glm::vec3(0.1f);
  lighting.lights = {&light, 1};
  Framebuffer fb(64, 64);
  fb.clear_color({0, 0, 0, 1});
  fb.clear_depth(1.0f);
  Renderer r;
  ASSERT_EQ(r.begin(fb, cam, lighting), RasterStatus::ok);
  DrawOptions o;
  o.material.specular = glm::vec3(0.0f);
  ASSERT_EQ(r.draw({pos, pos, idx}, o), RasterStatus::ok);
  ASSERT_EQ(r.end(), RasterStatus::ok);
  // Lambert: bright where the normal faces the light (centre), dark at the limb.
  const auto centre = fb.pixel(32, 32) & 0xff, limb = fb.pixel(32, 32 + 15) & 0xff;
  EXPECT_GT(centre, 180u);
  EXPECT_LT(limb, centre * 3 / 4);
  EXPECT_LT(fb.depth_at(32, 32), 1.0f);

  // Unlit override: exactly the override colour; x-ray over it blends 25 % and keeps the depth.
  Framebuffer fb2(64, 64);
  fb2.clear_color({0, 0, 0, 1});
  fb2.clear_depth(1.0f);
  ASSERT_EQ(r.begin(fb2, cam, lighting), RasterStatus::ok);
  o.shading = ShadingModel::unlit;
  o.color_override = glm::vec4(1, 0, 0, 1);
  ASSERT_EQ(r.draw({pos, pos, idx}, o), RasterStatus::ok);
  ASSERT_EQ(r.end(), RasterStatus::ok);
  EXPECT_EQ(fb2.pixel(32, 32), 0xff0000ffu);
  const float depth_before = fb2.depth_at(32, 32);
  ASSERT_EQ(r.begin(fb2, cam, lighting), RasterStatus::ok);
  DrawOptions x = o;
  x.xray = true;
  x.color_override = glm::vec4(0, 0, 1, 1);
  x.model = glm::translate(glm::mat4(1.0f), glm::vec3(0, 0, 0.5f));  // in front
  ASSERT_EQ(r.draw({pos, pos, idx}, x), RasterStatus::ok);
  ASSERT_EQ(r.end(), RasterStatus::ok);
  const auto p = fb2.pixel(32, 32);
  EXPECT_NEAR(int(p & 0xff), 191, 1);
  EXPECT_NEAR(int((p >> 16) & 0xff), 64, 1);
  EXPECT_EQ(fb2.depth_at(32, 32), depth_before);
}

TEST(Renderer, DepthCueingBlendsTowardsTheFogColour) {
  std::vector<glm::vec3> quad = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  Camera cam = Camera::look_at({0, 0, 10}, {0, 0, 0}, {0, 1, 0});
  cam.set_perspective(0.5f, 1.0f, 0.1f, 100.0f);
  Lighting lighting;
  lighting.depth_cue = {true, {0, 1, 0}, 0.0f, 20.0f, 0.0f};  // b = (20 - 10) / 20 = 0.5
  Framebuffer fb(32, 32);
  fb.clear_color({0, 0, 0, 1});
  Renderer r;
  ASSERT_EQ(r.begin(fb, cam, lighting), RasterStatus::ok);
  DrawOptions o;
  o.shading = ShadingModel::phong;
  o.color_override = glm::vec4(1, 0, 0, 1);
  lighting.ambient_light = glm::vec3(1.0f);
  ASSERT_EQ(r.begin(fb, cam, lighting), RasterStatus::ok);
  ASSERT_EQ(r.draw({quad, {}, {}}, o), RasterStatus::ok);
  ASSERT_EQ(r.end(), RasterStatus::ok);
  const auto p = fb.pixel(16, 16);
  EXPECT_NEAR(int(p & 0xff), 128, 2);         // red halved
  EXPECT_NEAR(int((p >> 8) & 0xff), 128, 2);  // green fog half
}

TEST(Renderer, FourSamplesSmoothEdges) {
  std::vector<glm::vec3> tri = {{-0.9f, -0.8f, 0}, {0.8f, -0.7f, 0}, {-0.3f, 0.9f, 0}};
  for (int samples : {1, 4}) {
    Framebuffer fb(48, 48);
    fb.clear_color({0, 0, 0, 1});
    Renderer r({samples, 1});
    ASSERT_EQ(r.begin(fb, ndc_camera(), {}), RasterStatus::ok);
    DrawOptions o;
    o.shading = ShadingModel::unlit;
    o.color_override = glm::vec4(1, 1, 1, 1);
    ASSERT_EQ(r.draw({tri, {}, {}}, o), RasterStatus::ok);
    ASSERT_EQ(r.end(), RasterStatus::ok);
    int partial = 0;
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 48; ++x) {
        const auto v = fb.pixel(x, y) & 0xff;
        partial += v != 0 && v != 255;
      }
    if (samples == 1) {
      EXPECT_EQ(partial, 0);
    } else {
      EXPECT_GT(partial, 40);
    }
  }
}

TEST(Renderer, PngOutputAndBadInput) {
  Framebuffer fb(16, 8);
  fb.clear_color({0.2f, 0.4f, 0.6f, 1});
  fb.clear_depth(1.0f);
  fb.depth()[5] = 0.5f;
  const auto dir = std::filesystem::temp_directory_path();
  EXPECT_EQ(write_color_png(fb, dir / "cullkit_raster_test.png"), RasterStatus::ok);
  EXPECT_EQ(write_depth_png(fb, dir / "cullkit_raster_test_depth.png", 1.0f), RasterStatus::ok);
  EXPECT_GT(std::filesystem::file_size(dir / "cullkit_raster_test.png"), 30u);
  EXPECT_EQ(write_color_png(fb, "/nonexistent-dir/x.png"), RasterStatus::io_error);
  EXPECT_THROW(Framebuffer(0, 5), std::invalid_argument);
  std::vector<float> small(3);
  EXPECT_THROW(Framebuffer(2, 2, {}, small), std::invalid_argument);
  EXPECT_THROW(Renderer({3, 0}), std::invalid_argument);
  Renderer r;
  std::vector<glm::vec3> tri = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_EQ(r.draw({tri, {}, {}}, {}), RasterStatus::not_in_frame);
  ASSERT_EQ(r.begin(fb, ndc_camera(), {}), RasterStatus::ok);
  const std::vector<std::uint32_t> bad = {0, 1, 7};
  EXPECT_EQ(r.draw({tri, {}, bad}, {}), RasterStatus::bad_index);
  tri[2].y = std::numeric_limits<float>::infinity();
  EXPECT_EQ(r.draw({tri, {}, {}}, {}), RasterStatus::non_finite_input);
  EXPECT_EQ(r.end(), RasterStatus::ok);
}

}  // namespace
}  // namespace cullkit
