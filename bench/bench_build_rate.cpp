// Triangle BVH build rate against Embree in the same run: the binned-SAH Bvh::build over the
// triangles of the shared MetalRoughSpheresNoTextures scene (1.04M triangles; a generated city
// when the shared data is absent) and Embree's own BVH build of the same triangles, as the oracle
// makes it (EmbreeScene::from_triangles: RTC_BUILD_QUALITY_HIGH, robust flag, buffers copied).
// Both builders run on TBB, so tbb::global_control caps both at the same thread count (arg 0: 1
// or 2 threads). Each iteration builds with both, alternating which goes first so that neither
// always runs on the other's warm caches; the counters are medians over the iterations: Mtri/s
// of each and ours / Embree (> 1: ours builds faster), and the SAH cost of our tree (ours_sah,
// BvhConfig's default costs) so that a faster build is seen not to cost tree quality. Same-run ratios stay
// meaningful on a loaded machine where absolute times do not. Run: bin/cullkit_bench
// --benchmark_filter=BuildRateVsEmbree
#include <cullkit/oracle/embree_scene.hpp>
#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/scene_generators.hpp>
#include <cullkit/spatial/bvh.hpp>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "bench_scenes.hpp"

namespace cullkit {
namespace {

// The flattened triangles (bench_scenes.hpp).
const bench::LargeTriangleScene& rate_scene() {
  return bench::large_triangle_scene();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

void BM_BuildRateVsEmbree(benchmark::State& state) {
  const bench::LargeTriangleScene& s = rate_scene();
  const TriangleMeshView mesh{s.oracle->positions(), s.oracle->indices()};
  const auto threads = static_cast<std::size_t>(state.range(0));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  const double mtri = static_cast<double>(mesh.triangle_count()) * 1e-6;
  std::vector<double> ours, embree, ratio;
  const auto seconds = [](auto t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::size_t k = 0;
  double sah = 0.0;
  for (auto _ : state) {
    double t_ours = 0.0, t_embree = 0.0;
    for (int pass = 0; pass < 2; ++pass) {
      if ((pass == 0) == (k % 2 == 0)) {
        const auto t0 = std::chrono::steady_clock::now();
        const Bvh bvh = Bvh::build(mesh);
        t_ours = seconds(t0);
        benchmark::DoNotOptimize(bvh.nodes().data());
        sah = bvh.sah_cost();
      } else {
        const auto t0 = std::chrono::steady_clock::now();
        const EmbreeScene e = EmbreeScene::from_triangles(mesh.positions, mesh.indices);
        t_embree = seconds(t0);
        benchmark::DoNotOptimize(&e);
      }
    }
    ours.push_back(mtri / t_ours);
    embree.push_back(mtri / t_embree);
    ratio.push_back(t_embree / t_ours);
    ++k;
  }
  state.counters["ours_Mtri_s"] = median(ours);
  state.counters["embree_Mtri_s"] = median(embree);
  state.counters["ours_over_embree"] = median(ratio);
  state.counters["threads"] = static_cast<double>(threads);
  state.counters["ours_sah"] = sah;
  state.SetLabel(s.name + " " + std::to_string(mesh.triangle_count()) + " triangles");
}
BENCHMARK(BM_BuildRateVsEmbree)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(5);

}  // namespace
}  // namespace cullkit
