// Orthographic views against the Embree oracle: the occlusion stage (linear depth re-encoded as
// w' = 1 / (4 - t)) and the cluster backface stage (cones against the view direction) run in
// orthographic projections too, with zero false culls, and they do cull (not vacuous).
#include <cullkit/raster/camera.hpp>
#include <cullkit/scene/open_scene.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>

#include "test_visibility_common.hpp"

namespace cullkit {
namespace {

// Seeded orthographic cameras: half with the eye inside the (grown) bounds looking in a random
// direction, half looking down at the scene from above at 20..80 degrees; random extents and both
// depth conventions.
std::vector<View> orthographic_views(const Aabb& bounds, std::size_t count, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  const glm::vec3 ext = bounds.max - bounds.min;
  const float diag = glm::length(ext) + 1.0f;
  std::vector<View> views;
  for (std::size_t i = 0; i < count; ++i) {
    glm::vec3 eye, dir;
    if (i % 2 == 0) {
      eye = bounds.min - 0.1f * ext + glm::vec3(u01(rng), u01(rng), u01(rng)) * 1.2f * ext;
      dir = glm::vec3(u01(rng) * 2 - 1, u01(rng) * 1.4f - 0.9f, u01(rng) * 2 - 1);
    } else {
      const float yaw = 6.2831853f * u01(rng), pitch = 0.35f + 1.05f * u01(rng);
      dir = glm::vec3(std::cos(yaw) * std::cos(pitch), -std::sin(pitch), std::sin(yaw) * std::cos(pitch));
      const glm::vec3 target = bounds.min + glm::vec3(u01(rng), 0.3f * u01(rng), u01(rng)) * ext;
      eye = target - dir * diag;
    }
    if (glm::length(dir) < 1e-3f) dir = glm::vec3(0, 0, -1);
    dir = glm::normalize(dir);
    const glm::vec3 up = std::fabs(dir.y) > 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
    const float half = diag * (0.03f + 0.3f * u01(rng));
    const DepthConvention depth = i % 3 == 2 ? DepthConvention::reversed : DepthConvention::standard;
    const glm::mat4 proj = orthographic_matrix(-half * 4.0f / 3.0f, half * 4.0f / 3.0f, -half, half,
                                               1e-3f * diag, 2.5f * diag, depth);
    View v = make_view(look_at_matrix(eye, eye + dir, up), proj, 64, 48, depth);
    v.eye = eye;
    views.push_back(v);
  }
  return views;
}

struct OrthoCase {
  const char* label;
  CullStage stages;
  CullStructure structure;
};

// Runs every case over the views; returns culls per reason summed over cases and views.
std::array<std::uint64_t, 5> sweep(const char* name, const Scene& scene, std::size_t count,
                                   std::uint32_t seed) {
  const OrthoCase cases[] = {
      {"frustum+occlusion/bvh", CullStage::frustum | CullStage::occlusion, CullStructure::bvh},
      {"frustum+occlusion/octree", CullStage::frustum | CullStage::occlusion, CullStructure::octree},
      {"occlusion/flat", CullStage::occlusion, CullStructure::flat},
      {"frustum+backface/bvh", CullStage::frustum | CullStage::backface, CullStructure::bvh},
      {"all/graph", CullStage::all, CullStructure::graph},
  };
  std::vector<Culler> cullers;
  std::vector<CullContext> contexts;
  for (const OrthoCase& c : cases) {
    CullerConfig cfg;
    cfg.stages = c.stages;
    cfg.structure = c.structure;
    cullers.push_back(Culler::build(scene, cfg));
    contexts.push_back(cullers.back().make_context());
  }
  const VisibilityOracle oracle(scene, cullers.front());
  const std::vector<View> views = orthographic_views(compute_stats(scene).bounds, count, seed);
  std::vector<CullReason> objects(cullers.front().object_count()), clusters(cullers.front().cluster_count());
  VisibilityImage image;
  std::array<std::uint64_t, 5> culled{};
  std::uint64_t visible = 0;
  for (std::size_t v = 0; v < views.size(); ++v) {
    EXPECT_TRUE(oracle.render(views[v], image)) << name << " view " << v;
    for (std::size_t c = 0; c < cullers.size(); ++c) {
      CullStats stats;
      EXPECT_EQ(cullers[c].cull(views[v], contexts[c], {objects, clusters}, &stats), CullStatus::ok);
      const VisibilityComparison cmp = oracle.compare(image, {objects, clusters});
      EXPECT_EQ(cmp.false_culls, 0u) << name << " " << cases[c].label << " view " << v << " (occlusion "
                                     << cmp.false_culls_by_reason[4] << ", backface "
                                     << cmp.false_culls_by_reason[3] << ")";
      EXPECT_EQ(cmp.cluster_false_culls, 0u) << name << " " << cases[c].label << " view " << v;
      visible += cmp.oracle_visible;
      culled[static_cast<std::size_t>(CullReason::occlusion)] += stats.occlusion.objects_culled;
      culled[static_cast<std::size_t>(CullReason::backface)] += stats.backface.clusters_culled;
    }
  }
  EXPECT_GT(visible, 0u) << name << ": the views see nothing";
  std::printf("[ortho] %-20s views %zu occlusion-culled objects %llu backface-culled clusters %llu\n", name,
              views.size(), static_cast<unsigned long long>(culled[4]),
              static_cast<unsigned long long>(culled[3]));
  return culled;
}

std::size_t views_per_scene() {
  return 200 / static_cast<std::size_t>(test::sanitizer_divisor());
}

TEST(VisibilityOrthographic, CityOcclusion) {
  const Scene scene = open_scene("gen:city:n=1500,seed=3");
  const auto culled = sweep("city-1500", scene, views_per_scene(), 11);
  EXPECT_GT(culled[4], 0u) << "occlusion never culled in orthographic views";
}

TEST(VisibilityOrthographic, RoomsOcclusion) {
  const Scene scene = open_scene("gen:rooms:n=800,seed=5");
  const auto culled = sweep("rooms-800", scene, views_per_scene(), 12);
  EXPECT_GT(culled[4], 0u) << "occlusion never culled in orthographic views";
}

TEST(VisibilityOrthographic, ClusteredBackfaceAndOcclusion) {
  const Scene scene = open_scene("gen:scatter:n=1000,seed=9,clustered=1");
  const auto culled = sweep("scatter-clustered", scene, views_per_scene() / 2, 13);
  EXPECT_GT(culled[3], 0u) << "backface never culled a cluster in orthographic views";
}

}  // namespace
}  // namespace cullkit
