// Scene graph update of a 1,000,000-object generated scene: full recomputation (world transforms,
// own bounds, subtree refit of every node) versus an incremental update() after moving 1% of the
// objects (different random objects every iteration, so nothing stays cached or predicted).
#include <cullkit/scene/scene_generators.hpp>

#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

namespace {

cullkit::Scene& million_scene() {
  static cullkit::Scene scene = cullkit::generate_scene("scatter:n=1000000,seed=1");
  return scene;
}

void BM_SceneGraphFullUpdate(benchmark::State& state) {
  cullkit::SceneGraph& g = million_scene().graph;
  for (auto _ : state) {
    g.update_all();
    benchmark::DoNotOptimize(g.subtree_bounds(0).aabb);
  }
  state.counters["nodes"] = static_cast<double>(g.size());
  state.counters["nodes/s"] = benchmark::Counter(
      static_cast<double>(g.size()) * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SceneGraphFullUpdate)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SceneGraphMoveOnePercent(benchmark::State& state) {
  cullkit::Scene& scene = million_scene();
  cullkit::SceneGraph& g = scene.graph;
  g.update_all();
  const std::vector<cullkit::NodeId> objects = scene.mesh_instances();
  const std::size_t moves = objects.size() / 100;
  std::uint64_t x = 0x9e3779b97f4a7c15ull;  // xorshift64: cheap, outside the measured work's cost
  auto next = [&x] {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return x;
  };
  std::size_t recomputed = 0, refitted = 0;
  float step = 0.01f;
  for (auto _ : state) {
    for (std::size_t i = 0; i < moves; ++i) {
      const cullkit::NodeId n = objects[next() % objects.size()];
      cullkit::LocalTransform l = g.local(n);
      l.translation.x += step;
      g.set_local(n, l);
    }
    step = -step;  // objects oscillate instead of drifting away
    g.update();
    recomputed += g.last_update_count();
    refitted += g.last_refit_count();
    benchmark::DoNotOptimize(g.subtree_bounds(0).aabb);
  }
  const auto it = static_cast<double>(state.iterations());
  state.counters["moved"] = static_cast<double>(moves);
  state.counters["recomputed"] = static_cast<double>(recomputed) / it;
  state.counters["refitted"] = static_cast<double>(refitted) / it;
}
BENCHMARK(BM_SceneGraphMoveOnePercent)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
