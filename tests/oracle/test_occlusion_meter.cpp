// OcclusionMeter: frustum survivors, hidden survivors and occlusion culls counted against the
// Embree oracle, at object and cluster level, agree with the culler's own per-unit reasons, obey
// H <= S and C <= H without false culls, and are not vacuous (the occlusion stage does cull).
#include <cullkit/oracle/occlusion_meter.hpp>
#include <cullkit/scene/open_scene.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <span>
#include <string>
#include <tuple>
#include <vector>

namespace cullkit {
namespace {

struct Pooled {
  OcclusionAccounting total;
  std::size_t views{0};
};

// Culls seeded views with `stages` and checks every view's accounting against a recount from the
// measured run's reasons and the oracle's visible sets.
Pooled sweep(const std::string& spec, CullStage stages, std::size_t count) {
  const Scene scene = open_scene(spec);
  CullerConfig cfg;
  cfg.stages = stages;
  const Culler culler = Culler::build(scene, cfg);
  CullContext ctx = culler.make_context();
  const VisibilityOracle oracle(scene, culler);
  OcclusionMeter meter(scene, culler);
  RandomViewParams rp;
  rp.count = count;
  rp.seed = 11;
  rp.width = 96;
  rp.height = 64;
  std::vector<CullReason> objects(culler.object_count()), clusters(culler.cluster_count());
  std::vector<std::uint8_t> seen_o(culler.object_count()), seen_c(culler.cluster_count());
  VisibilityImage image;
  Pooled pooled;
  for (const View& view : random_views(scene, rp)) {
    SCOPED_TRACE(spec + " view " + std::to_string(pooled.views));
    EXPECT_EQ(culler.cull(view, ctx, {objects, clusters}), CullStatus::ok);
    EXPECT_TRUE(oracle.render(view, image));
    const VisibilityComparison cmp = oracle.compare(image, {objects, clusters});
    EXPECT_EQ(cmp.false_culls, 0u);
    EXPECT_EQ(cmp.cluster_false_culls, 0u);
    const OcclusionAccounting a = meter.measure(view, oracle, image, {objects, clusters});
    oracle.visible_sets(image, seen_o, seen_c);
    // The frustum stage's reasons are truthful: a unit the measured run says the frustum culled
    // is one the frustum-only twin culls, so survivors = units whose reason is not frustum.
    auto recount = [](std::span<const CullReason> r, std::span<const std::uint8_t> seen, bool frustum_on) {
      OcclusionShare s;
      for (std::size_t i = 0; i < r.size(); ++i) {
        const bool survivor = !frustum_on || r[i] != CullReason::frustum;
        s.frustum_survivors += survivor;
        s.hidden_survivors += survivor && !seen[i];
        s.occlusion_culled += r[i] == CullReason::occlusion;
      }
      return s;
    };
    const bool frustum_on = has_stage(stages, CullStage::frustum);
    for (const auto& [got, want, units] :
         {std::tuple{a.objects, recount(objects, seen_o, frustum_on), culler.object_count()},
          std::tuple{a.clusters, recount(clusters, seen_c, frustum_on), culler.cluster_count()}}) {
      EXPECT_EQ(got.frustum_survivors, want.frustum_survivors);
      EXPECT_EQ(got.hidden_survivors, want.hidden_survivors);
      EXPECT_EQ(got.occlusion_culled, want.occlusion_culled);
      EXPECT_LE(got.hidden_survivors, got.frustum_survivors);
      EXPECT_LE(got.occlusion_culled, got.hidden_survivors);
      EXPECT_LE(got.frustum_survivors, units);
      if (!frustum_on) {
        EXPECT_EQ(got.frustum_survivors, units);
      }
      if (got.hidden_survivors > 0) {
        EXPECT_GE(got.share(), 0.0);
        EXPECT_LE(got.share(), 1.0);
      } else {
        EXPECT_TRUE(std::isnan(got.share()));
      }
    }
    pooled.total.objects += a.objects;
    pooled.total.clusters += a.clusters;
    ++pooled.views;
  }
  return pooled;
}

TEST(OcclusionMeter, CityObjects) {
  const Pooled p = sweep("gen:city:n=1500,seed=3", CullStage::frustum | CullStage::occlusion, 24);
  EXPECT_GT(p.total.objects.occlusion_culled, 0u) << "the occlusion stage culls in a city";
  EXPECT_LT(p.total.objects.frustum_survivors, 24u * 1501u) << "the frustum stage culls too";
  EXPECT_EQ(p.total.clusters.frustum_survivors, 0u) << "city buildings are not clustered";
  EXPECT_TRUE(std::isnan(p.total.clusters.share()));
}

TEST(OcclusionMeter, ClusteredScatterClusters) {
  const Pooled p =
      sweep("gen:scatter:n=600,seed=9,clustered=1", CullStage::frustum | CullStage::occlusion, 24);
  EXPECT_GT(p.total.clusters.frustum_survivors, 0u);
  EXPECT_GT(p.total.clusters.hidden_survivors, 0u);
  EXPECT_GT(p.total.clusters.occlusion_culled, 0u) << "hidden clusters are culled";
}

TEST(OcclusionMeter, WithoutFrustumEveryUnitSurvives) {
  const Pooled p = sweep("gen:rooms:n=400,seed=2", CullStage::occlusion, 9);
  EXPECT_GT(p.total.objects.occlusion_culled, 0u);
}

TEST(OcclusionMeter, NoOcclusionStageCullsNothing) {
  const Pooled p = sweep("gen:city:n=800,seed=1", CullStage::frustum | CullStage::backface, 9);
  EXPECT_EQ(p.total.objects.occlusion_culled, 0u);
  EXPECT_GT(p.total.objects.hidden_survivors, 0u);
  EXPECT_EQ(p.total.objects.share(), 0.0);
}

}  // namespace
}  // namespace cullkit
