// Spatial indices: build time (10k/100k/1M generated objects, 1 and 2 threads; the largest
// shared scene's triangles), frustum and overlap queries against brute force, closest-hit ray
// throughput against Embree's rtcIntersect1, and dynamic updates (loose octree moves, BVH refit).
// Ratios (index vs brute force, ours vs Embree) come from the medians of these benchmarks.
#include <cullkit/oracle/embree_scene.hpp>
#include <cullkit/oracle/ray_check.hpp>
#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/scene_generators.hpp>
#include <cullkit/spatial/bsp.hpp>
#include <cullkit/spatial/bvh.hpp>
#include <cullkit/spatial/kd_tree.hpp>
#include <cullkit/spatial/loose_octree.hpp>
#include <cullkit/spatial/loose_quadtree.hpp>
#include <cullkit/spatial/triangle_rays.hpp>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>
#include <glm/gtc/matrix_transform.hpp>

#include "bench_scenes.hpp"
#include "plane_set_visitor.hpp"
#include "test_data.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <span>
#include <type_traits>
#include <vector>

namespace {

using namespace cullkit;

// Object boxes of a generated scene (cached per kind and size).
const std::vector<BoxPrimitive>& objects(int kind, std::size_t n) {
  static std::map<std::pair<int, std::size_t>, std::vector<BoxPrimitive>> cache;
  auto& v = cache[{kind, n}];
  if (v.empty()) {
    const Scene scene =
        kind == 0 ? generate_scatter(ScatterParams{n, 1, false, 0.0f}) : generate_city(CityParams{n, 1});
    for (NodeId node = 0; node < scene.graph.size(); ++node) {
      if (scene.graph.mesh(node) == no_mesh) continue;
      v.push_back({static_cast<PrimitiveId>(node), scene.graph.own_bounds(node).aabb});
    }
  }
  return v;
}

Aabb bounds_of(std::span<const BoxPrimitive> prims) {
  Aabb b;
  for (const BoxPrimitive& p : prims) b.expand(p.bounds);
  return b;
}

template <class Index>
void BM_Build(benchmark::State& state) {
  const auto& prims = objects(static_cast<int>(state.range(2)), static_cast<std::size_t>(state.range(0)));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(state.range(1)));
  for (auto _ : state) {
    Index index = Index::build(prims);
    benchmark::DoNotOptimize(index.stats().nodes);
  }
  // Inverted rates are seconds per item (the console prints them with SI prefixes, e.g. 84n).
  state.counters["seconds_per_object"] =
      benchmark::Counter(static_cast<double>(prims.size()),
                         benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  // N log N growth shows as a flat time / (N log2 N) across 10k, 100k and 1M.
  const double n = static_cast<double>(prims.size());
  state.counters["seconds_per_n_log2_n"] =
      benchmark::Counter(n * std::log2(std::max(n, 2.0)),
                         benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.SetLabel(state.range(2) == 0 ? "scatter" : "city");
}
#define CULLKIT_BUILD_ARGS                                \
  ArgsProduct({{10000, 100000, 1000000}, {1, 2}, {0, 1}}) \
      ->Unit(benchmark::kMillisecond)                     \
      ->UseRealTime()                                     \
      ->Iterations(1)                                     \
      ->Repetitions(3)                                    \
      ->ReportAggregatesOnly(true)
BENCHMARK(BM_Build<Bvh>)->CULLKIT_BUILD_ARGS;
BENCHMARK(BM_Build<KdTree>)->CULLKIT_BUILD_ARGS;
BENCHMARK(BM_Build<LooseOctree>)->CULLKIT_BUILD_ARGS;
BENCHMARK(BM_Build<LooseQuadtree>)->CULLKIT_BUILD_ARGS;
BENCHMARK(BM_Build<Bsp>)
    ->ArgsProduct({{10000, 100000}, {1, 2}, {0, 1}})  // no 1M: about 1 s per 100k already
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);

// Triangles of the largest shared scene, flattened (bench_scenes.hpp).
using SharedTriangles = bench::LargeTriangleScene;
const SharedTriangles& shared_triangles() {
  return bench::large_triangle_scene();
}

template <class Index>
void BM_BuildSharedTriangles(benchmark::State& state) {
  const SharedTriangles& s = shared_triangles();
  const TriangleMeshView mesh{s.oracle->positions(), s.oracle->indices()};
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    Index index = Index::build(mesh);
    benchmark::DoNotOptimize(index.stats().nodes);
  }
  state.SetLabel(s.name + " " + std::to_string(mesh.triangle_count()) + " triangles");
}
BENCHMARK(BM_BuildSharedTriangles<Bvh>)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_BuildSharedTriangles<KdTree>)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);

// 64 random frusta over the scene box.
std::vector<std::array<Plane, 6>> frusta(const Aabb& box) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<std::array<Plane, 6>> out;
  for (int i = 0; i < 64; ++i) {
    const glm::vec3 eye = box.min + glm::vec3(u(rng), 0.1f + 0.2f * u(rng), u(rng)) * (box.max - box.min);
    const glm::vec3 target = box.min + glm::vec3(u(rng), 0.0f, u(rng)) * (box.max - box.min);
    const glm::mat4 vp = glm::perspective(1.0f, 1.6f, 0.5f, glm::length(box.max - box.min) * 0.3f) *
                         glm::lookAt(eye, target + glm::vec3(0.01f), glm::vec3(0, 1, 0));
    const glm::mat4 m = glm::transpose(vp);
    const glm::vec4 p[6] = {m[3] + m[0], m[3] - m[0], m[3] + m[1], m[3] - m[1], m[3] + m[2], m[3] - m[2]};
    std::array<Plane, 6> planes;
    for (int k = 0; k < 6; ++k) {
      const float len = glm::length(glm::vec3(p[k]));
      planes[static_cast<std::size_t>(k)] = Plane{glm::vec3(p[k]) / len, p[k].w / len};
    }
    out.push_back(planes);
  }
  return out;
}

template <class Index>
void BM_Frustum(benchmark::State& state) {
  const auto& prims = objects(1, 100000);
  const Index index = Index::build(prims);
  const auto fr = frusta(bounds_of(prims));
  std::vector<PrimitiveId> out(prims.size());
  QueryScratch scratch;
  std::size_t i = 0;
  std::size_t emitted = 0;
  for (auto _ : state) {
    PlaneSetCollector c{fr[i++ % fr.size()], out};
    index.frustum(c, scratch);
    emitted += c.count;
    benchmark::DoNotOptimize(c.count);
  }
  state.counters["visible_avg"] = static_cast<double>(emitted) / static_cast<double>(state.iterations());
}
void BM_FrustumBruteForce(benchmark::State& state) {
  const auto& prims = objects(1, 100000);
  const auto fr = frusta(bounds_of(prims));
  std::vector<PrimitiveId> out(prims.size());
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& planes = fr[i++ % fr.size()];
    std::size_t count = 0;
    for (const BoxPrimitive& p : prims) {
      if (classify_planes(planes, p.bounds, all_planes).containment != Containment::outside)
        out[count++] = p.id;
    }
    benchmark::DoNotOptimize(count);
  }
}
BENCHMARK(BM_Frustum<Bvh>)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Frustum<BvhSphere>)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Frustum<KdTree>)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Frustum<LooseOctree>)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Frustum<LooseQuadtree>)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Frustum<Bsp>)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FrustumBruteForce)->Unit(benchmark::kMicrosecond);

std::vector<Aabb> query_boxes(const Aabb& box) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<Aabb> out;
  const glm::vec3 size = box.max - box.min;
  for (int i = 0; i < 256; ++i) {
    const glm::vec3 c = box.min + glm::vec3(u(rng), u(rng), u(rng)) * size;
    out.push_back(Aabb{c - size * 0.02f, c + size * 0.02f});
  }
  return out;
}

template <class Index>
void BM_Overlap(benchmark::State& state) {
  const auto& prims = objects(1, 100000);
  const Index index = Index::build(prims);
  const auto qs = query_boxes(bounds_of(prims));
  QueryScratch scratch;
  std::size_t i = 0;
  for (auto _ : state) {
    std::size_t count = 0;
    index.overlap(
        qs[i++ % qs.size()], [&](PrimitiveId) { ++count; }, scratch);
    benchmark::DoNotOptimize(count);
  }
}
void BM_OverlapBruteForce(benchmark::State& state) {
  const auto& prims = objects(1, 100000);
  const auto qs = query_boxes(bounds_of(prims));
  std::size_t i = 0;
  for (auto _ : state) {
    const Aabb& q = qs[i++ % qs.size()];
    std::size_t count = 0;
    for (const BoxPrimitive& p : prims) count += detail::boxes_overlap(p.bounds, q) ? 1 : 0;
    benchmark::DoNotOptimize(count);
  }
}
BENCHMARK(BM_Overlap<Bvh>)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Overlap<KdTree>)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Overlap<LooseOctree>)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Overlap<Bsp>)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OverlapBruteForce)->Unit(benchmark::kMicrosecond);

// Ray throughput: 100,000 rays of the standard mix, single thread, closest hit. BM_RaysIndex
// uses each index's fast path (prepare_triangles: the 4-wide RayBvh for the BVH, the RayKdTree
// over a KdTreeConfig::for_rays() tree for the KD-tree) one ray at a time; BM_RaysBatch traces
// the same rays with the layout's batch query (closest_hits, RayBatchMode::automatic:
// interleaved on this scene); BM_RaysBvhBinary and BM_RaysKdTreeScalar are the scalar traversals
// the layouts replaced (the KD-tree one with the default config). Embree: rtcIntersect1 per ray
// (BM_RaysEmbree, the reference rate) and its ray-stream API rtcIntersect1M (BM_RaysEmbreeStream).
// Casts the 100k rays through `index` with `triangles` (any prepare_triangles() result).
template <class Index, class Prepared>
void cast_rays(benchmark::State& state, const Index& index, const Prepared& triangles,
               std::span<const Ray> rays, const std::string& label) {
  for (auto _ : state) {
    std::size_t hits = 0;
    for (const Ray& r : rays) hits += closest_triangle_hit(index, triangles, r).hit() ? 1 : 0;
    benchmark::DoNotOptimize(hits);
  }
  state.counters["Mrays_per_s"] = benchmark::Counter(static_cast<double>(rays.size()) * 1e-6,
                                                     benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(label);
}
// The build each index's ray benchmark uses.
template <class Index>
Index build_for_rays(const TriangleMeshView& mesh) {
  if constexpr (std::is_same_v<Index, KdTree>) {
    return KdTree::build(mesh, KdTreeConfig::for_rays());
  } else {
    return Index::build(mesh);
  }
}
template <class Index>
void BM_RaysIndex(benchmark::State& state) {
  const SharedTriangles& s = shared_triangles();
  const TriangleMeshView mesh{s.oracle->positions(), s.oracle->indices()};
  const Index index = build_for_rays<Index>(mesh);
  cast_rays(state, index, prepare_triangles(index, mesh),
            make_ray_mix(mesh.positions, mesh.indices, 100000, 1), s.name);
}
template <class Index>
void BM_RaysBatch(benchmark::State& state) {
  const SharedTriangles& s = shared_triangles();
  const TriangleMeshView mesh{s.oracle->positions(), s.oracle->indices()};
  const Index index = build_for_rays<Index>(mesh);
  const auto layout = prepare_triangles(index, mesh);
  const auto rays = make_ray_mix(mesh.positions, mesh.indices, 100000, 1);
  std::vector<RayHit> hits(rays.size());
  for (auto _ : state) {
    if (!closest_triangle_hits(index, layout, rays, hits)) state.SkipWithError("batch size mismatch");
    benchmark::DoNotOptimize(hits.data());
    benchmark::ClobberMemory();
  }
  state.counters["Mrays_per_s"] = benchmark::Counter(static_cast<double>(rays.size()) * 1e-6,
                                                     benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(s.name + (batch_interleaves(RayBatchMode::automatic, layout.memory_bytes())
                               ? " interleaved"
                               : " sequential"));
}
void BM_RaysBvhBinary(benchmark::State& state) {
  const SharedTriangles& s = shared_triangles();
  const TriangleMeshView mesh{s.oracle->positions(), s.oracle->indices()};
  const Bvh index = Bvh::build(mesh);
  cast_rays(state, index, PreparedTriangles(mesh, index.leaf_ids()),
            make_ray_mix(mesh.positions, mesh.indices, 100000, 1), s.name);
}
void BM_RaysKdTreeScalar(benchmark::State& state) {
  const SharedTriangles& s = shared_triangles();
  const TriangleMeshView mesh{s.oracle->positions(), s.oracle->indices()};
  const KdTree index = KdTree::build(mesh);
  cast_rays(state, index, PreparedTriangles(mesh), make_ray_mix(mesh.positions, mesh.indices, 100000, 1),
            s.name);
}
void BM_RaysEmbree(benchmark::State& state) {
  const SharedTriangles& s = shared_triangles();
  const auto rays = make_ray_mix(s.oracle->positions(), s.oracle->indices(), 100000, 1);
  for (auto _ : state) {
    std::size_t hits = 0;
    for (const Ray& r : rays) hits += s.oracle->intersect(r).hit() ? 1 : 0;
    benchmark::DoNotOptimize(hits);
  }
  state.counters["Mrays_per_s"] = benchmark::Counter(static_cast<double>(rays.size()) * 1e-6,
                                                     benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(s.name);
}
void BM_RaysEmbreeStream(benchmark::State& state) {
  const SharedTriangles& s = shared_triangles();
  const auto rays = make_ray_mix(s.oracle->positions(), s.oracle->indices(), 100000, 1);
  std::vector<OracleHit> hits(rays.size());
  for (auto _ : state) {
    s.oracle->intersect_stream(rays, hits);
    benchmark::DoNotOptimize(hits.data());
    benchmark::ClobberMemory();
  }
  state.counters["Mrays_per_s"] = benchmark::Counter(static_cast<double>(rays.size()) * 1e-6,
                                                     benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(s.name);
}
BENCHMARK(BM_RaysIndex<Bvh>)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RaysBatch<Bvh>)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RaysBvhBinary)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RaysIndex<KdTree>)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RaysBatch<KdTree>)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RaysKdTreeScalar)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RaysEmbree)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RaysEmbreeStream)->Unit(benchmark::kMillisecond);

// Dynamic: move 10% of 100k objects per frame (a different tenth each frame, seeded steps).
struct MovingObjects {
  std::vector<Aabb> boxes;
  std::mt19937 rng{3};
  std::uniform_real_distribution<float> step{-1.0f, 1.0f};
  std::size_t frame{0};

  explicit MovingObjects(std::span<const BoxPrimitive> prims) : boxes(prims.size()) {
    for (std::size_t i = 0; i < prims.size(); ++i) boxes[i] = prims[i].bounds;
  }
  // Moves this frame's tenth of the boxes and calls moved(i) after each.
  template <class F>
  void next_frame(F&& moved) {
    for (std::size_t i = frame % 10; i < boxes.size(); i += 10) {
      const glm::vec3 d(step(rng), step(rng), step(rng));
      boxes[i].min += d;
      boxes[i].max += d;
      moved(i);
    }
    ++frame;
  }
};

void BM_LooseOctreeMove10Percent(benchmark::State& state) {
  const auto& prims = objects(0, 100000);
  LooseOctree tree = LooseOctree::build(prims);
  MovingObjects moving(prims);
  for (auto _ : state) {
    moving.next_frame([&](std::size_t i) {
      benchmark::DoNotOptimize(tree.move(static_cast<ObjectHandle>(i), moving.boxes[i]));
    });
  }
}
void BM_BvhRefit(benchmark::State& state) {
  const auto& prims = objects(0, 100000);
  Bvh bvh = Bvh::build(prims);
  MovingObjects moving(prims);
  for (auto _ : state) {
    moving.next_frame([](std::size_t) {});
    benchmark::DoNotOptimize(bvh.refit(moving.boxes));
  }
}
BENCHMARK(BM_LooseOctreeMove10Percent)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BvhRefit)->Unit(benchmark::kMillisecond);

}  // namespace
