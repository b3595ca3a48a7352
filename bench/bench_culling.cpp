// Per-frame culling cost on generated scenes: frustum only per structure, frustum + occlusion,
// portal vs frustum only (rooms), against brute force (scalar test of every object's AABB).
// Views cycle through 64 seeded random cameras so the branch predictor cannot memorise a frame.
// Counters: culled fraction per stage (frustum_culled, occlusion_culled, portal_culled) and mean
// stage times. Run: bin/cullkit_bench --benchmark_filter=Cull --benchmark_repetitions=5
//   --benchmark_report_aggregates_only=true (medians; the ratio to BruteForce is the speed-up).
#include <cullkit/culling/culler.hpp>
#include <cullkit/oracle/visibility_oracle.hpp>
#include <cullkit/scene/open_scene.hpp>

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
  double frustum = 0, occlusion = 0, portal = 0, frames = 0, frustum_ms = 0, occlusion_ms = 0, portal_ms = 0;
  for (auto _ : state) {
    CullStats st;
    const CullStatus s = culler.cull(views[i++ % views.size()], ctx, {out, {}}, &st);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(out.data());
    const double n = static_cast<double>(culler.object_count());
    frustum += static_cast<double>(st.frustum.objects_culled) / n;
    occlusion += static_cast<double>(st.occlusion.objects_culled) / n;
    portal += static_cast<double>(st.portal.objects_culled) / n;
    frustum_ms += st.frustum.ms;
    occlusion_ms += st.occlusion.ms;
    portal_ms += st.portal.ms;
    frames += 1;
  }
  state.counters["objects"] = static_cast<double>(culler.object_count());
  state.counters["frustum_culled"] = frustum / frames;
  state.counters["occlusion_culled"] = occlusion / frames;
  state.counters["portal_culled"] = portal / frames;
  // Mean stage times (ms) from CullStats, to split the frame time per stage.
  state.counters["frustum_ms"] = frustum_ms / frames;
  if (has_stage(stages, CullStage::occlusion)) state.counters["occlusion_ms"] = occlusion_ms / frames;
  if (has_stage(stages, CullStage::portal)) state.counters["portal_ms"] = portal_ms / frames;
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

#define CULL_STRUCTURES(prefix, spec, stages)                           \
  CULL_BENCH(prefix##_Flat, spec, stages, CullStructure::flat);         \
  CULL_BENCH(prefix##_Graph, spec, stages, CullStructure::graph);       \
  CULL_BENCH(prefix##_Bvh, spec, stages, CullStructure::bvh);           \
  CULL_BENCH(prefix##_Octree, spec, stages, CullStructure::octree);     \
  CULL_BENCH(prefix##_Quadtree, spec, stages, CullStructure::quadtree); \
  CULL_BENCH(prefix##_Kdtree, spec, stages, CullStructure::kdtree);     \
  CULL_BENCH(prefix##_Bsp, spec, stages, CullStructure::bsp)

// Frustum only, every structure (ratio to BM_CullCity*_BruteForce below).
CULL_STRUCTURES(BM_CullCity100k_Frustum, city100k, CullStage::frustum);
CULL_STRUCTURES(BM_CullCity1M_Frustum, city1m, CullStage::frustum);
// Frustum + occlusion for the hierarchies the occlusion stage is usually paired with.
CULL_BENCH(BM_CullCity100k_FrustumOcclusion_Bvh, city100k, CullStage::frustum | CullStage::occlusion,
           CullStructure::bvh);
CULL_BENCH(BM_CullCity100k_FrustumOcclusion_Octree, city100k, CullStage::frustum | CullStage::occlusion,
           CullStructure::octree);
CULL_BENCH(BM_CullCity100k_FrustumOcclusion_Kdtree, city100k, CullStage::frustum | CullStage::occlusion,
           CullStructure::kdtree);
CULL_BENCH(BM_CullCity1M_FrustumOcclusion_Bvh, city1m, CullStage::frustum | CullStage::occlusion,
           CullStructure::bvh);
CULL_BENCH(BM_CullCity1M_FrustumOcclusion_Octree, city1m, CullStage::frustum | CullStage::occlusion,
           CullStructure::octree);
CULL_BENCH(BM_CullCity1M_FrustumOcclusion_Kdtree, city1m, CullStage::frustum | CullStage::occlusion,
           CullStructure::kdtree);
// Rooms: portal culling against frustum only.
CULL_BENCH(BM_CullRooms20k_Frustum_Bvh, rooms, CullStage::frustum, CullStructure::bvh);
CULL_BENCH(BM_CullRooms20k_PortalFrustum_Bvh, rooms, CullStage::portal | CullStage::frustum,
           CullStructure::bvh);
CULL_BENCH(BM_CullRooms20k_PortalFrustumOcclusion_Bvh, rooms,
           CullStage::portal | CullStage::frustum | CullStage::occlusion, CullStructure::bvh);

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
