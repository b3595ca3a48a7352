// Per-frame culling cost on generated scenes: frustum only per structure, frustum + occlusion,
// portal vs frustum only (rooms), against brute force (scalar test of every object's AABB).
// Views cycle through 64 seeded random cameras so the branch predictor cannot memorise a frame.
// Counters: culled fraction per stage (frustum_culled, occlusion_culled, portal_culled).
#include <cullkit/culling/culler.hpp>
#include <cullkit/oracle/visibility_oracle.hpp>
#include <cullkit/scene/scene_generators.hpp>

#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace cullkit {
namespace {

const Scene& cached_scene(const std::string& spec) {
  static std::map<std::string, std::unique_ptr<Scene>> cache;
  auto& p = cache[spec];
  if (!p) p = std::make_unique<Scene>(open_scene(spec));
  return *p;
}

std::vector<View> bench_views(const Scene& scene) {
  RandomViewParams rp;
  rp.count = 64;
  rp.seed = 42;
  rp.width = 1280;
  rp.height = 720;
  return random_views(compute_stats(scene).bounds, rp);
}

void run_culler(benchmark::State& state, const std::string& spec, CullStage stages, CullStructure structure) {
  const Scene& scene = cached_scene(spec);
  CullerConfig cfg;
  cfg.stages = stages;
  cfg.structure = structure;
  const Culler culler = Culler::build(scene, cfg);
  CullContext ctx = culler.make_context();
  const std::vector<View> views = bench_views(scene);
  std::vector<CullReason> out(culler.object_count());
  std::size_t i = 0;
  double frustum = 0, occlusion = 0, portal = 0, frames = 0;
  for (auto _ : state) {
    CullStats st;
    const CullStatus s = culler.cull(views[i++ % views.size()], ctx, {out, {}}, &st);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(out.data());
    const double n = static_cast<double>(culler.object_count());
    frustum += static_cast<double>(st.frustum.objects_culled) / n;
    occlusion += static_cast<double>(st.occlusion.objects_culled) / n;
    portal += static_cast<double>(st.portal.objects_culled) / n;
    frames += 1;
  }
  state.counters["objects"] = static_cast<double>(culler.object_count());
  state.counters["frustum_culled"] = frustum / frames;
  state.counters["occlusion_culled"] = occlusion / frames;
  state.counters["portal_culled"] = portal / frames;
}

// Brute force: every object's AABB against the six planes, scalar, no hierarchy.
void run_brute(benchmark::State& state, const std::string& spec) {
  const Scene& scene = cached_scene(spec);
  CullerConfig cfg;
  cfg.structure = CullStructure::flat;
  const Culler culler = Culler::build(scene, cfg);
  std::vector<Aabb> boxes(culler.object_count());
  for (std::uint32_t o = 0; o < boxes.size(); ++o) boxes[o] = culler.object_bounds(o);
  const std::vector<View> views = bench_views(scene);
  std::vector<std::uint8_t> out(boxes.size());
  std::size_t i = 0;
  for (auto _ : state) {
    const View& v = views[i++ % views.size()];
    const PlaneSet ps = frustum_from_matrix(v.view_projection, v.depth);
    for (std::size_t o = 0; o < boxes.size(); ++o) out[o] = classify(ps, boxes[o]) != Containment::outside;
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["objects"] = static_cast<double>(boxes.size());
}

const char* const city100k = "gen:city:n=100000,seed=1";
const char* const city1m = "gen:city:n=1000000,seed=1";
const char* const rooms = "gen:rooms:n=20000,seed=1";

#define CULL_BENCH(name, spec, stages, structure) \
  void name(benchmark::State& s) {                \
    run_culler(s, spec, stages, structure);       \
  }                                               \
  BENCHMARK(name)->Unit(benchmark::kMillisecond)

CULL_BENCH(BM_CullCity100k_Frustum_Flat, city100k, CullStage::frustum, CullStructure::flat);
CULL_BENCH(BM_CullCity100k_Frustum_Graph, city100k, CullStage::frustum, CullStructure::graph);
CULL_BENCH(BM_CullCity100k_Frustum_Bvh, city100k, CullStage::frustum, CullStructure::bvh);
CULL_BENCH(BM_CullCity100k_FrustumOcclusion_Bvh, city100k, CullStage::frustum | CullStage::occlusion,
           CullStructure::bvh);
CULL_BENCH(BM_CullCity1M_Frustum_Flat, city1m, CullStage::frustum, CullStructure::flat);
CULL_BENCH(BM_CullCity1M_Frustum_Graph, city1m, CullStage::frustum, CullStructure::graph);
CULL_BENCH(BM_CullCity1M_Frustum_Bvh, city1m, CullStage::frustum, CullStructure::bvh);
CULL_BENCH(BM_CullCity1M_FrustumOcclusion_Bvh, city1m, CullStage::frustum | CullStage::occlusion,
           CullStructure::bvh);
CULL_BENCH(BM_CullRooms20k_Frustum_Bvh, rooms, CullStage::frustum, CullStructure::bvh);
CULL_BENCH(BM_CullRooms20k_PortalFrustum_Bvh, rooms, CullStage::portal | CullStage::frustum,
           CullStructure::bvh);

void BM_CullCity100k_BruteForce(benchmark::State& s) {
  run_brute(s, city100k);
}
BENCHMARK(BM_CullCity100k_BruteForce)->Unit(benchmark::kMillisecond);
void BM_CullCity1M_BruteForce(benchmark::State& s) {
  run_brute(s, city1m);
}
BENCHMARK(BM_CullCity1M_BruteForce)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cullkit
