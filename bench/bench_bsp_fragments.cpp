// Split-mode geometry BSP (BspConfig::split_triangles) against the plain geometry BSP: build time
// on a generated 10k-triangle soup and on a shared scene, fragments per triangle, and the
// back-to-front traversal per eye (fragments for the split BSP, primitives for the plain one).
#include <cullkit/oracle/raster_check.hpp>
#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/spatial/bsp.hpp>

#include <benchmark/benchmark.h>

#include "test_data.hpp"

#include <random>
#include <string>
#include <vector>

namespace {

using namespace cullkit;

struct Triangles {
  std::vector<glm::vec3> positions;
  std::vector<std::uint32_t> indices;
  std::string name;
  [[nodiscard]] TriangleMeshView view() const { return TriangleMeshView{positions, indices}; }
};

// 10,000 triangles with corners within 3 units of centres uniform in [-50, 50]^3: about a third
// of them cross another triangle.
const Triangles& soup() {
  static const Triangles t = [] {
    Triangles out;
    std::mt19937 rng(12345);
    std::uniform_real_distribution<float> pos(-50.0f, 50.0f), off(-3.0f, 3.0f);
    for (int i = 0; i < 10000; ++i) {
      const glm::vec3 c(pos(rng), pos(rng), pos(rng));
      for (int k = 0; k < 3; ++k) {
        out.indices.push_back(static_cast<std::uint32_t>(out.positions.size()));
        out.positions.push_back(c + glm::vec3(off(rng), off(rng), off(rng)));
      }
    }
    out.name = "soup 10k";
    return out;
  }();
  return t;
}

// Shared scenes: 1 = Sauerbraten_zdm2 (58,772 triangles, a game level whose walls, floors and
// props cross each other), 2 = MetalRoughSpheresNoTextures (1,040,409 triangles, the largest
// shared scene; its split build takes about 7 s here, which is still reasonable for one
// iteration). Empty when the shared data is absent.
const Triangles& shared_scene(int which) {
  static Triangles scenes[2];
  static const char* const paths[2] = {"Sauerbraten_zdm2/zdm2.glb",
                                       "MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.gltf"};
  static const char* const names[2] = {"zdm2", "MetalRoughSpheres 1M"};
  Triangles& out = scenes[which - 1];
  if (!out.positions.empty()) return out;
  const auto dir = cullkit::test::shared_data_dir();
  if (!dir) return out;
  try {
    out.positions = world_triangles(load_gltf(*dir / "scenes" / paths[which - 1]));
  } catch (const std::exception&) {
    out.positions.clear();
    return out;
  }
  out.indices.resize(out.positions.size());
  for (std::size_t i = 0; i < out.indices.size(); ++i) out.indices[i] = static_cast<std::uint32_t>(i);
  out.name = names[which - 1];
  return out;
}

const Triangles& input(int which) {
  return which == 0 ? soup() : shared_scene(which);
}

BspConfig config(bool split, float reference_factor = 4.0f) {
  BspConfig cfg;
  cfg.split_triangles = split;
  cfg.max_reference_factor = reference_factor;
  return cfg;
}

// range(0): 0 = soup, 1 = zdm2, 2 = the 1M-triangle scene; range(1): 1 = split mode; range(2):
// max_reference_factor (the default 4, and 16: what the soup needs for an exact order).
void BM_BspFragmentsBuild(benchmark::State& state) {
  const Triangles& tris = input(static_cast<int>(state.range(0)));
  if (tris.positions.empty()) {
    state.SkipWithError("shared data not found (set CULLKIT_DATA or place it at ../shared)");
    return;
  }
  const bool split = state.range(1) != 0;
  std::size_t fragments = 0, inexact = 0, references = 0;
  for (auto _ : state) {
    const Bsp bsp = Bsp::build(tris.view(), config(split, static_cast<float>(state.range(2))));
    fragments = bsp.fragments().size();
    inexact = bsp.inexact_fragments();
    references = bsp.references().size();
    benchmark::DoNotOptimize(bsp.nodes().data());
  }
  const double n = static_cast<double>(tris.view().triangle_count());
  state.counters["references_per_triangle"] = static_cast<double>(references) / n;
  if (split) {
    state.counters["fragments_per_triangle"] = static_cast<double>(fragments) / n;
    state.counters["inexact_fraction"] =
        static_cast<double>(inexact) / std::max(1.0, static_cast<double>(fragments));
  }
  state.SetLabel(tris.name + (split ? " split" : " plain") + " factor " + std::to_string(state.range(2)));
}
BENCHMARK(BM_BspFragmentsBuild)
    ->ArgsProduct({{0, 1}, {0, 1}, {4, 16}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);
BENCHMARK(BM_BspFragmentsBuild)
    ->ArgsProduct({{2}, {0, 1}, {4}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

// Back-to-front traversal from 64 eyes spread over the scene box, per eye: every fragment
// (split) or every primitive (plain, with the mailbox) handed to a trivial callback.
void BM_BspBackToFront(benchmark::State& state) {
  const Triangles& tris = input(static_cast<int>(state.range(0)));
  if (tris.positions.empty()) {
    state.SkipWithError("shared data not found (set CULLKIT_DATA or place it at ../shared)");
    return;
  }
  const bool split = state.range(1) != 0;
  const Bsp bsp = Bsp::build(tris.view(), config(split));
  Aabb box;
  for (const glm::vec3& p : tris.positions) box.expand(p);
  std::vector<glm::vec3> eyes;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int e = 0; e < 64; ++e)
    eyes.push_back(box.min + glm::vec3(u(rng), u(rng), u(rng)) * (box.max - box.min));
  QueryScratch scratch;
  std::size_t e = 0;
  std::uint64_t sum = 0;
  for (auto _ : state) {
    const glm::vec3& eye = eyes[e++ % eyes.size()];
    if (split) {
      bsp.back_to_front_fragments(eye, [&](std::uint32_t f) {
        sum += f;
        return true;
      });
    } else {
      bsp.back_to_front(
          eye,
          [&](PrimitiveId id) {
            sum += id;
            return true;
          },
          scratch);
    }
    benchmark::DoNotOptimize(sum);
  }
  const double items = static_cast<double>(split ? bsp.fragments().size() : bsp.size());
  state.counters["items"] = items;
  state.counters["seconds_per_item"] =
      benchmark::Counter(items, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.SetLabel(tris.name + (split ? " fragments" : " primitives"));
}
BENCHMARK(BM_BspBackToFront)->ArgsProduct({{0, 1, 2}, {0, 1}})->Unit(benchmark::kMicrosecond);

}  // namespace
