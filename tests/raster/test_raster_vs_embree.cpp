// Depth of the rasterizer against Embree rays through pixel centres: clipping cases with raw
// triangles, and every shared scene from seeded views (contract in <cullkit/oracle/raster_check.hpp>).
#include <cullkit/oracle/embree_scene.hpp>
#include <cullkit/scene/open_scene.hpp>

#include <gtest/gtest.h>

#include <cullkit/oracle/raster_check.hpp>
#include "raster_test_util.hpp"
#include "test_data.hpp"

#include <nlohmann/json.hpp>

#include <fstream>
#include <random>

namespace cullkit {
namespace {

// Large random triangles around the eye: many cross the near plane or lie behind the camera.
TEST(RasterVsEmbree, TrianglesCrossingTheNearPlaneAndBehindTheCamera) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> u(-6.0f, 6.0f);
  std::vector<glm::vec3> pos;
  std::vector<std::uint32_t> idx;
  for (int i = 0; i < 60; ++i) {
    const glm::vec3 c(u(rng), u(rng), u(rng));
    for (int k = 0; k < 3; ++k) {
      pos.push_back(c + 0.6f * glm::vec3(u(rng), u(rng), u(rng)));
      idx.push_back(std::uint32_t(pos.size() - 1));
    }
  }
  const EmbreeScene oracle = EmbreeScene::from_triangles(pos, idx);
  for (DepthConvention conv : {DepthConvention::standard, DepthConvention::reversed}) {
    for (int view = 0; view < 3; ++view) {
      Camera cam = Camera::look_at({0.1f * view, 0.2f, 0.3f}, {1.0f, -0.5f * view, -2.0f}, {0, 1, 0});
      cam.set_depth_convention(conv);
      cam.set_perspective(1.4f, 1.25f, 0.05f, 40.0f);
      const int w = 160, h = 128;
      std::vector<glm::vec4> clip(pos.size());
      ASSERT_EQ(transform_to_clip(pos, cam.view_projection(), clip), RasterStatus::ok);
      std::vector<float> depth(w * h, far_depth(conv));
      DepthRasterizer r;
      DepthRasterOptions o;
      o.depth = conv;
      o.compare = conv == DepthConvention::standard ? DepthCompare::less : DepthCompare::greater;
      ASSERT_EQ(r.render(clip, depth, w, h, o), RasterStatus::ok);
      EXPECT_GT(r.stats().clipped, 0u);
      int agree = 0, hits = 0;
      const Viewport vp{w, h, true};
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const Ray ray = cam.ray_through_ndc(vp.pixel_centre_ndc(x, y));
          const OracleHit hit = oracle.intersect(ray);
          const float d = depth[y * w + x];
          const bool covered = d != far_depth(conv);
          hits += hit.hit();
          if (covered != hit.hit()) continue;
          if (covered && std::abs(cam.view_depth_from_ndc(d) - hit.t) > 1e-3f * hit.t) continue;
          ++agree;
        }
      EXPECT_GT(hits, w * h / 10);
      EXPECT_GE(double(agree) / (w * h), 0.995) << "view " << view << " conv " << int(conv);
    }
  }
}

TEST(RasterVsEmbree, GeneratedSceneAgreesOnSilhouettesOnly) {
  const Scene scene = open_scene("gen:city:n=60,seed=3");
  const EmbreeScene oracle = EmbreeScene::from_scene(scene);
  const auto c = cullkit::compare_with_embree(scene, oracle, 4, 160, 120);
  EXPECT_GT(c.covered, c.pixels / 10);
  EXPECT_GE(c.agree_fraction(), 0.995);
  EXPECT_EQ(c.disagree_off_silhouette, 0u);
}

TEST(RasterVsEmbree, EverySharedScene) {
  CULLKIT_REQUIRE_SHARED_DATA(data);
  std::ifstream f(data / "scenes" / "manifest.json");
  ASSERT_TRUE(f) << "manifest.json missing";
  const auto manifest = nlohmann::json::parse(f);
  int compared = 0;
  for (const auto& entry : manifest) {
    if (entry.value("split", "") != "shared") continue;
    if (test::sanitizer_divisor() > 1 && entry.value("triangles_instanced", 0) > 200000) continue;
    const auto path = data / "scenes" / entry["name"].get<std::string>() / entry["main"].get<std::string>();
    SCOPED_TRACE(path.string());
    const Scene scene = open_scene(path.string());
    if (scene.mesh_instances().empty()) continue;
    const EmbreeScene oracle = EmbreeScene::from_scene(scene);
    const int views = 3;
    const auto c = cullkit::compare_with_embree(scene, oracle, views, 128, 96);
    EXPECT_GE(c.agree_fraction(), 0.995);
    EXPECT_EQ(c.disagree_off_silhouette, 0u);
    ++compared;
  }
  EXPECT_GT(compared, 5);
}

}  // namespace
}  // namespace cullkit
