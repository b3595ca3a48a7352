// Moving scenes through the engine object API: per frame, 10% of a 100k-object city moves
// (gen:city:n=100000,seed=1,moving=0.1; seeded circular paths at 60 frames per second), the
// engine passes the new world matrices to Culler::set_worlds() (the *PerId variants: one
// set_world() per id), calls update() and culls one view (frustum only, one thread). The time per
// iteration is set_world + update + cull; counters split it (set_ms, update_ms, cull_ms).
// 600 iterations (10 s of motion) per run, so that the first frames' page faults do not dominate.
// World matrices are computed before the timed loop (60 frames, played forwards and backwards so
// that motion stays continuous), so only the culler's work is timed.
// BM_MotionTeleport100k_Bvh{Sync,Background}: the same movers jump to random places every frame,
// so the BVH degrades past its rebuild factor within a few frames: synchronous full rebuilds
// against CullerConfig::background_rebuild (mean and max update_ms, rebuilds, in_flight = share
// of updates with a rebuild running on the worker).
// BM_MotionBvhSah: 1,000 frames of the circular motion with update() only, the SAH cost of the
// BVH (UpdateStats::sah_cost) against a fresh binned-SAH build over the same boxes (same leaf
// cost) at frames 1, 250, 500, 750 and 1000 (counters sah_vs_fresh_fN), and the rebuilds.
// Run: bin/cullkit_bench --benchmark_filter=Motion --benchmark_repetitions=5
//   --benchmark_report_aggregates_only=true
#include <cullkit/culling/culler.hpp>
#include <cullkit/oracle/visibility_oracle.hpp>
#include <cullkit/scene/open_scene.hpp>
#include <cullkit/scene/scene_motion.hpp>
#include <cullkit/spatial/bvh.hpp>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <random>
#include <string>
#include <vector>

namespace cullkit {
namespace {

constexpr const char* kMovingCity = "gen:city:n=100000,seed=1,moving=0.1";
constexpr int kFrames = 60;

// The moving city, its objects' ids and every moving object's world matrix per frame.
struct MovingScene {
  Scene scene;
  SceneMotion motion;
  std::vector<std::vector<glm::mat4>> world;  // [frame][moving node]
  std::vector<View> views;

  MovingScene() : scene(open_scene(kMovingCity)), motion(generate_motion(scene, motion_params(kMovingCity))) {
    world.resize(kFrames);
    for (int f = 0; f < kFrames; ++f) {
      motion.apply(scene.graph, f / 60.0);
      scene.graph.update();
      for (const NodeId n : motion.nodes) world[f].push_back(scene.graph.world(n));
    }
    motion.apply(scene.graph, 0.0);
    scene.graph.update();
    RandomViewParams rp;
    rp.count = 64;
    rp.seed = 42;
    rp.width = 1280;
    rp.height = 720;
    views = random_views(compute_stats(scene).bounds, rp);
  }
};

const MovingScene& moving_scene() {
  static const MovingScene s;
  return s;
}

// Frame index of iteration i: 0..59 then back down, so no frame jumps.
int frame_of(std::size_t i) {
  const auto k = static_cast<int>(i % (2 * kFrames - 2));
  return k < kFrames ? k : 2 * kFrames - 2 - k;
}

// Feeds: how the engine hands the matrices over (one set_world() per id, or set_worlds()) and
// which motion plays (the scene's circular paths, or the movers teleported to random places
// every frame, which degrades the BVH past its rebuild factor within a few frames).
enum class Feed { per_id, batch };

void run_motion(benchmark::State& state, CullStructure structure, Feed feed, bool teleport = false,
                bool background = false) {
  const MovingScene& ms = moving_scene();
  CullerConfig cfg;
  cfg.structure = structure;
  cfg.clusters.enabled = false;
  cfg.background_rebuild = background;
  Culler culler = Culler::build(ms.scene, cfg);
  std::vector<std::uint32_t> ids;
  for (const NodeId n : ms.motion.nodes) ids.push_back(culler.object_of_node(n));
  CullContext ctx = culler.make_context();
  std::vector<CullReason> out(culler.object_count());
  std::vector<std::vector<glm::mat4>> jumps;
  if (teleport) {
    // Random places over the city, seeded, one set per frame.
    const Aabb b = compute_stats(ms.scene).bounds;
    std::mt19937 rng(9);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    jumps.resize(kFrames);
    for (auto& f : jumps) {
      for (std::size_t k = 0; k < ids.size(); ++k) {
        const glm::vec3 at(b.min.x + u01(rng) * (b.max.x - b.min.x), 0.0f,
                           b.min.z + u01(rng) * (b.max.z - b.min.z));
        glm::mat4 w = ms.world[0][k];
        w[3] = glm::vec4(at.x, w[3].y, at.z, 1.0f);
        f.push_back(w);
      }
    }
  }
  std::size_t i = 0;
  double set_ms = 0, update_ms = 0, max_update_ms = 0, cull_ms = 0, visible = 0, rebuilds = 0, frames = 0;
  double in_flight = 0;
  for (auto _ : state) {
    const std::size_t f = static_cast<std::size_t>(frame_of(i));
    const std::vector<glm::mat4>& w = teleport ? jumps[f] : ms.world[f];
    const auto t0 = std::chrono::steady_clock::now();
    if (feed == Feed::batch) {
      (void)culler.set_worlds(ids, w);
    } else {
      for (std::size_t k = 0; k < ids.size(); ++k) (void)culler.set_world(ids[k], w[k]);
    }
    set_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const UpdateStats us = culler.update();
    CullStats st;
    const CullStatus s = culler.cull(ms.views[i % ms.views.size()], ctx, {out, {}}, &st);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(out.data());
    update_ms += us.ms;
    max_update_ms = std::max(max_update_ms, us.ms);
    cull_ms += st.total_ms;
    visible += static_cast<double>(st.objects_visible);
    rebuilds += us.rebuilt ? 1 : 0;
    in_flight += us.rebuild_in_flight ? 1 : 0;
    frames += 1;
    ++i;
  }
  state.counters["moving"] = static_cast<double>(ids.size());
  state.counters["set_ms"] = set_ms / frames;
  state.counters["update_ms"] = update_ms / frames;
  state.counters["cull_ms"] = cull_ms / frames;
  state.counters["visible"] = visible / frames;
  state.counters["rebuilds"] = rebuilds;
  if (teleport) {
    state.counters["max_update_ms"] = max_update_ms;
    state.counters["in_flight"] = in_flight / frames;
  }
}

#define CULLKIT_MOTION_BENCH(name, ...) \
  void name(benchmark::State& state) {  \
    run_motion(state, __VA_ARGS__);     \
  }                                     \
  BENCHMARK(name)->Unit(benchmark::kMillisecond)->Iterations(600)

CULLKIT_MOTION_BENCH(BM_MotionCity100k_Bvh, CullStructure::bvh, Feed::batch);
CULLKIT_MOTION_BENCH(BM_MotionCity100k_BvhPerId, CullStructure::bvh, Feed::per_id);
CULLKIT_MOTION_BENCH(BM_MotionCity100k_Octree, CullStructure::octree, Feed::batch);
CULLKIT_MOTION_BENCH(BM_MotionCity100k_OctreePerId, CullStructure::octree, Feed::per_id);
CULLKIT_MOTION_BENCH(BM_MotionCity100k_Quadtree, CullStructure::quadtree, Feed::batch);
CULLKIT_MOTION_BENCH(BM_MotionCity100k_Kdtree, CullStructure::kdtree, Feed::batch);
CULLKIT_MOTION_BENCH(BM_MotionCity100k_Flat, CullStructure::flat, Feed::batch);
// Rebuild-heavy motion: the synchronous rebuild against the background one (same frames).
CULLKIT_MOTION_BENCH(BM_MotionTeleport100k_BvhSync, CullStructure::bvh, Feed::batch, true, false);
CULLKIT_MOTION_BENCH(BM_MotionTeleport100k_BvhBackground, CullStructure::bvh, Feed::batch, true, true);

// SAH cost of the BVH over 1,000 frames against a fresh binned-SAH build of the same boxes.
void BM_MotionBvhSah(benchmark::State& state) {
  const MovingScene& ms = moving_scene();
  for (auto _ : state) {
    Scene scene = ms.scene;
    CullerConfig cfg;
    cfg.clusters.enabled = false;
    Culler culler = Culler::build(scene, cfg);
    std::vector<std::uint32_t> ids;
    for (const NodeId n : ms.motion.nodes) ids.push_back(culler.object_of_node(n));
    double rebuilds = 0;
    for (int f = 1; f <= 1000; ++f) {
      ms.motion.apply(scene.graph, f / 60.0);
      scene.graph.update();
      for (std::size_t k = 0; k < ids.size(); ++k)
        (void)culler.set_world(ids[k], scene.graph.world(ms.motion.nodes[k]));
      const UpdateStats us = culler.update();
      rebuilds += us.rebuilt ? 1 : 0;
      if (f != 1 && f % 250 != 0) continue;
      std::vector<BoxPrimitive> prims;
      for (std::uint32_t o = 0; o < culler.object_count(); ++o) {
        if (!culler.object_bounds(o).empty()) prims.push_back({o, culler.object_bounds(o)});
      }
      BvhConfig bc;
      bc.max_leaf_size = cfg.leaf_size;
      bc.intersection_cost = 0.125f;  // the culler's BVH builds with its leaf-box cost
      const double fresh = Bvh::build(prims, bc).sah_cost();
      state.counters["sah_vs_fresh_f" + std::to_string(f)] = us.sah_cost / fresh;
    }
    state.counters["rebuilds"] = rebuilds;
    std::vector<StructureNode> nodes;
    culler.structure_nodes(1000, nodes);
    state.counters["nodes"] = static_cast<double>(nodes.size());
  }
}
BENCHMARK(BM_MotionBvhSah)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace cullkit
