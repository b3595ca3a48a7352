// Load time of the largest shared glTF scene (by bytes on disk), parse to finished Scene:
// container and JSON checks, tinygltf, validation, mesh conversion, Scene::add_mesh (bounds and
// topology) and the graph update. Also the 1M-triangle scene compressed at run time with
// gltfpack and draco_transcoder (tests/common/compressed_scenes.hpp), against the same scene
// rewritten uncompressed by gltfpack (-noq: the same node and mesh structure as -cc).
#include "compressed_scenes.hpp"
#include "test_data.hpp"

#include <cullkit/scene/gltf_loader.hpp>

#include <benchmark/benchmark.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <optional>

namespace {

/// The main file of the manifest entry with the largest `key` (total_bytes or
/// triangles_unique), or nullopt.
std::optional<std::filesystem::path> largest_shared_scene(const char* key) {
  const auto dir = cullkit::test::shared_data_dir();
  if (!dir) return std::nullopt;
  std::ifstream in(*dir / "scenes" / "manifest.json");
  if (!in) return std::nullopt;
  const nlohmann::json manifest = nlohmann::json::parse(in);
  std::optional<std::filesystem::path> best;
  std::uint64_t best_bytes = 0;
  for (const auto& e : manifest) {
    const auto bytes = e.value(key, std::uint64_t{0});
    if (bytes > best_bytes) {
      best_bytes = bytes;
      best = *dir / "scenes" / e["name"].get<std::string>() / e["main"].get<std::string>();
    }
  }
  return best;
}

void load_largest(benchmark::State& state, const char* key) {
  const auto file = largest_shared_scene(key);
  if (!file) {
    state.SkipWithError("shared scenes not found (set CULLKIT_DATA or place them at ../shared/scenes)");
    return;
  }
  std::size_t triangles = 0;
  for (auto _ : state) {
    const cullkit::Scene scene = cullkit::load_gltf(*file);
    triangles = 0;
    for (const auto& m : scene.meshes) triangles += m.triangle_count();
    benchmark::DoNotOptimize(triangles);
  }
  state.SetLabel(file->filename().string());
  state.counters["triangles"] = static_cast<double>(triangles);
  state.counters["file_MB"] = static_cast<double>(std::filesystem::file_size(*file)) / 1e6;
  state.counters["triangles_per_s"] =
      benchmark::Counter(static_cast<double>(triangles), benchmark::Counter::kIsIterationInvariantRate);
}
/// The largest file on disk (Sauerbraten_zdm2, 3.5 MB GLB).
void BM_LoadLargestSharedSceneBytes(benchmark::State& state) {
  load_largest(state, "total_bytes");
}
/// The most triangles (MetalRoughSpheresNoTextures, 1.04 M triangles).
void BM_LoadLargestSharedSceneTriangles(benchmark::State& state) {
  load_largest(state, "triangles_unique");
}
/// MetalRoughSpheresNoTextures as shipped (variant -1) or as compressed_variants()[variant].
void BM_LoadMetalRoughSpheres(benchmark::State& state) {
  const auto dir = cullkit::test::shared_data_dir();
  const auto original =
      dir ? std::optional<std::filesystem::path>(*dir / "scenes" / "MetalRoughSpheresNoTextures" /
                                                 "MetalRoughSpheresNoTextures.gltf")
          : std::nullopt;
  if (!original || !std::filesystem::exists(*original)) {
    state.SkipWithError("shared scenes not found (set CULLKIT_DATA or place them at ../shared/scenes)");
    return;
  }
  std::filesystem::path file = *original;
  std::string label = "original";
  if (state.range(0) >= 0) {
    const auto& variant = cullkit::test::compressed_variants()[static_cast<std::size_t>(state.range(0))];
    std::string why;
    const auto packed = cullkit::test::make_compressed(*original, variant, "bench", why);
    if (!packed) {
      state.SkipWithError(why.c_str());
      return;
    }
    file = *packed;
    label = variant.name;
  }
  std::size_t triangles = 0;
  for (auto _ : state) {
    const cullkit::Scene scene = cullkit::load_gltf(file);
    triangles = 0;
    for (const auto& m : scene.meshes) triangles += m.triangle_count();
    benchmark::DoNotOptimize(triangles);
  }
  state.SetLabel(label);
  state.counters["triangles"] = static_cast<double>(triangles);
  state.counters["file_MB"] = static_cast<double>(std::filesystem::file_size(file)) / 1e6;
}
// -1 original, then compressed_variants(): gltfpack -cc, -c, -cf, quantized, -vpn, -noq, draco.
BENCHMARK(BM_LoadMetalRoughSpheres)->DenseRange(-1, 6)->Unit(benchmark::kMillisecond)->MinTime(0.5);

BENCHMARK(BM_LoadLargestSharedSceneBytes)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_LoadLargestSharedSceneTriangles)->Unit(benchmark::kMillisecond)->MinTime(1.0);

}  // namespace
