// Rasterizer benchmarks: depth-only fill rate on the shared triangle sets (../shared/bench) at
// 512x256 and 1920x1080 with 1 and 2 threads (items/s = triangles/s), and one shaded 1920x1080
// 4x anti-aliased frame of the largest shared scene (ms).
#include <cullkit/raster/depth_rasterizer.hpp>
#include <cullkit/raster/renderer.hpp>
#include <cullkit/scene/open_scene.hpp>

#include <benchmark/benchmark.h>
#include <nlohmann/json.hpp>

#include "bench_draw_scene.hpp"
#include "bench_triangle_sets.hpp"
#include "test_data.hpp"

#include <fstream>
#include <map>
#include <memory>
#include <string>

namespace cullkit {
namespace {

using bench::fill_sizes;
using bench::triangle_sets;

void BM_DepthFill(benchmark::State& state) {
  const int set = int(state.range(0)), size = int(state.range(1)), threads = int(state.range(2));
  const auto* tris = bench::load_triangle_set(set);
  if (tris == nullptr) {
    state.SkipWithError((std::string("shared triangle set absent: ") + triangle_sets[set]).c_str());
    return;
  }
  const int w = fill_sizes[size][0], h = fill_sizes[size][1];
  std::vector<float> depth(std::size_t(w) * h);
  DepthRasterizer r;
  DepthRasterOptions o;
  o.threads = threads;
  for (auto _ : state) {
    state.PauseTiming();
    std::fill(depth.begin(), depth.end(), 1.0f);
    state.ResumeTiming();
    if (r.render(*tris, depth, w, h, o) != RasterStatus::ok) state.SkipWithError("render failed");
    benchmark::DoNotOptimize(depth.data());
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(tris->size() / 3));
  state.SetLabel(std::string(triangle_sets[set]) + " " + std::to_string(w) + "x" + std::to_string(h) + " t" +
                 std::to_string(threads));
}
BENCHMARK(BM_DepthFill)
    ->ArgsProduct({{0, 1, 2}, {0, 1}, {1, 2}})
    ->ArgNames({"set", "size", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_ShadedFrame4xAA(benchmark::State& state) {
  const auto dir = test::shared_data_dir();
  if (!dir) {
    state.SkipWithError("shared scenes absent");
    return;
  }
  std::ifstream mf(*dir / "scenes" / "manifest.json");
  if (!mf) {
    state.SkipWithError("manifest.json absent");
    return;
  }
  const auto manifest = nlohmann::json::parse(mf);
  std::string best;
  long long most = -1;
  for (const auto& e : manifest) {
    if (e.value("split", "") == "shared" && e.value("triangles_instanced", 0ll) > most) {
      most = e.value("triangles_instanced", 0ll);
      best = (*dir / "scenes" / e["name"].get<std::string>() / e["main"].get<std::string>()).string();
    }
  }
  static std::unique_ptr<Scene> scene;
  if (!scene) scene = std::make_unique<Scene>(open_scene(best));
  const SceneStats stats = compute_stats(*scene);
  const glm::vec3 c = 0.5f * (stats.bounds.min + stats.bounds.max);
  const float radius = 0.5f * glm::length(stats.bounds.max - stats.bounds.min);
  Camera cam = Camera::look_at(c + glm::vec3(0.3f, 0.4f, 1.0f) * radius * 1.1f, c, {0, 1, 0});
  cam.set_perspective(0.9f, 1920.0f / 1080.0f, radius * 1e-3f, radius * 10.0f);
  const Light light{Light::Kind::point, c + glm::vec3(1, 2, 1) * radius, {0, -1, 0}, glm::vec3(1.0f)};
  Lighting lighting;
  lighting.lights = {&light, 1};
  Framebuffer fb(1920, 1080);
  Renderer r({4, 0});
  const auto instances = scene->mesh_instances();
  for (auto _ : state) {
    fb.clear_color({0.1f, 0.1f, 0.12f, 1});
    fb.clear_depth(1.0f);
    (void)r.begin(fb, cam, lighting);
    bench::draw_scene(r, *scene, instances, [](const Primitive&, Material&) {});
    (void)r.end();
    benchmark::DoNotOptimize(fb.color().data());
  }
  state.SetLabel(best + " " + std::to_string(most) + " triangles");
}
BENCHMARK(BM_ShadedFrame4xAA)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace
}  // namespace cullkit
