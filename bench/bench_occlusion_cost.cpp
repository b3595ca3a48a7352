// The occlusion stage's cost against the frustum stage's, per view (issue target: where the
// stage culls ~nothing it costs < 10% of the frustum stage plus 0.05 ms).
//
// Per scene: the 30 seeded random_views at 640x360 of `cullkit validate --views 30 --seed 1`
// (gen:city overview: one camera above the city's centre looking down). The culler (frustum +
// occlusion, bvh, default OcclusionConfig) culls them; the counters are medians over the views of
// CullStats::frustum.ms and occlusion.ms, the share of the stage's tested units it culled, and
// the budget 0.1 frustum_ms + 0.05 ms:
//   <scene>/run       futile_frames = 0: every view runs the stage (the per-view cost)
//   <scene>/rest      the default temporal rest, each view held for `held` frames (a still
//                     camera): ms are the means over its frames, then the median over the views
// Time = frustum + occlusion ms per view (manual time). Not a test: nothing is asserted.
// Run: bin/cullkit_bench --benchmark_filter=OcclusionCost
#include <cullkit/culling/culler.hpp>
#include <cullkit/oracle/visibility_oracle.hpp>
#include <cullkit/scene/open_scene.hpp>

#include <benchmark/benchmark.h>
#include <glm/gtc/matrix_transform.hpp>

#include "test_data.hpp"

#include <algorithm>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace cullkit {
namespace {

constexpr std::size_t view_count = 30;
constexpr int view_width = 640, view_height = 360;
constexpr int held = 16;  // frames each view is held in the `rest` runs

struct CostScene {
  std::string error;  // non-empty: skip with this message
  std::unique_ptr<Scene> scene;
  std::vector<View> views;
};

// The camera of a city overview: above the centre at 0.6 of the larger horizontal extent,
// looking down at the centre (tilted a little so the up vector is defined).
View overview(const Scene& scene) {
  const Culler all = Culler::build(scene, CullerConfig{});
  Aabb b = all.object_bounds(0);
  for (std::uint32_t o = 1; o < all.object_count(); ++o) {
    b.min = glm::min(b.min, all.object_bounds(o).min), b.max = glm::max(b.max, all.object_bounds(o).max);
  }
  const glm::vec3 c = 0.5f * (b.min + b.max), e = b.max - b.min;
  const float up = 0.6f * std::max(e.x, e.z);
  const glm::vec3 eye = c + glm::vec3(0.0f, up, 0.1f * up);
  const glm::mat4 v = glm::lookAt(eye, c, glm::vec3(0.0f, 1.0f, 0.0f));
  const glm::mat4 p = glm::perspective(1.0f, float(view_width) / float(view_height), 0.5f, 4.0f * up);
  return make_view(v, p, view_width, view_height);
}

const CostScene& cost_scene(const std::string& spec, bool city_overview) {
  static std::map<std::string, std::unique_ptr<CostScene>> cache;
  auto& p = cache[spec];
  if (p) return *p;
  p = std::make_unique<CostScene>();
  try {
    p->scene = std::make_unique<Scene>(open_scene(spec));
    if (city_overview) {
      p->views.push_back(overview(*p->scene));
    } else {
      RandomViewParams rp;
      rp.count = view_count;
      rp.seed = 1;
      rp.width = view_width;
      rp.height = view_height;
      p->views = random_views(*p->scene, rp);
    }
    if (p->views.empty()) p->error = "no valid view";
  } catch (const std::exception& e) {
    p->error = std::string("cannot set up ") + spec + ": " + e.what();
  }
  return *p;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

void BM_OcclusionCost(benchmark::State& state, std::string spec, bool city_overview, bool rest) {
  const CostScene& s = cost_scene(spec, city_overview);
  if (!s.error.empty()) {
    state.SkipWithError(s.error.c_str());
    return;
  }
  CullerConfig cfg;
  cfg.stages = CullStage::frustum | CullStage::occlusion;
  cfg.structure = CullStructure::bvh;
  if (!rest) cfg.occlusion.futile_frames = 0;
  const Culler c = Culler::build(*s.scene, cfg);
  CullContext ctx = c.make_context();
  std::vector<CullReason> objects(c.object_count()), clusters(c.cluster_count());
  const int frames = rest ? held : 1;
  // A context allocates on its first frames: one untimed pass first, as an engine's steady state.
  for (const View& v : s.views) (void)c.cull(v, ctx, {objects, clusters});
  std::vector<double> frustum_ms(s.views.size()), occlusion_ms(s.views.size()), culled(s.views.size());
  std::vector<double> ran(s.views.size());
  double passes = 0.0;
  for (auto _ : state) {
    double ms = 0.0;
    for (std::size_t i = 0; i < s.views.size(); ++i) {
      double f = 0.0, o = 0.0, tested = 0.0, cut = 0.0, runs = 0.0;
      for (int k = 0; k < frames; ++k) {
        CullStats st;
        (void)c.cull(s.views[i], ctx, {objects, clusters}, &st);
        benchmark::DoNotOptimize(objects.data());
        f += st.frustum.ms, o += st.occlusion.ms;
        tested += double(st.occlusion.objects_tested + st.occlusion.clusters_tested);
        cut += double(st.occlusion.objects_culled + st.occlusion.clusters_culled);
        runs += st.occlusion_rested ? 0.0 : 1.0;
      }
      ms += (f + o) / frames;
      // Running sums over passes: the medians below are of per-view means.
      frustum_ms[i] += f / frames, occlusion_ms[i] += o / frames;
      culled[i] = tested > 0.0 ? cut / tested : 0.0;
      ran[i] = runs / frames;
    }
    passes += 1.0;
    state.SetIterationTime(ms * 1e-3 / double(s.views.size()));
  }
  std::vector<double> budget(s.views.size()), ratio(s.views.size());
  for (std::size_t i = 0; i < s.views.size(); ++i) {
    frustum_ms[i] /= passes, occlusion_ms[i] /= passes;
    budget[i] = 0.1 * frustum_ms[i] + 0.05;
    ratio[i] = occlusion_ms[i] / budget[i];
  }
  std::size_t within = 0;
  for (double r : ratio) within += r < 1.0 ? 1 : 0;
  state.counters["frustum_ms"] = median(frustum_ms);
  state.counters["occlusion_ms"] = median(occlusion_ms);
  state.counters["budget_ms"] = median(budget);
  state.counters["occlusion_over_budget"] = median(ratio);  // < 1: the target holds (median view)
  state.counters["views_within"] = double(within) / double(s.views.size());
  state.counters["culled_share"] = median(culled);  // of the units the stage tested
  state.counters["frames_run"] = median(ran);
  state.SetLabel(std::to_string(s.views.size()) + " views");
}

const bool registered = [] {
  const auto add = [](const std::string& name, const std::string& spec, bool city_overview) {
    for (const bool rest : {false, true}) {
      benchmark::RegisterBenchmark(("BM_OcclusionCost/" + name + (rest ? "/rest" : "/run")).c_str(),
                                   BM_OcclusionCost, spec, city_overview, rest)
          ->Unit(benchmark::kMillisecond)
          ->UseManualTime()
          ->MinTime(0.05);
    }
  };
  add("City10kOverview", "gen:city:n=10000,seed=1", true);
  const auto dir = test::shared_data_dir();
  if (!dir) return true;
  const std::pair<const char*, const char*> shared[] = {
      {"LowPolyTerrain", "LowPolyTerrain/terrain.glb"},
      {"VianneyHouse2", "VianneyHouse2/scene.gltf"},
      {"RecursiveSkeletons", "RecursiveSkeletons/RecursiveSkeletons.glb"},
      {"OrientationTest", "OrientationTest/OrientationTest.gltf"},
  };
  for (const auto& [name, file] : shared) add(name, (*dir / "scenes" / file).string(), false);
  return true;
}();

}  // namespace
}  // namespace cullkit
