// libFuzzer target: arbitrary bytes into load_gltf_from_memory(). Every input must either load
// or throw LoadError; anything else (a crash, a sanitizer report, another exception, a leak,
// a timeout or unbounded memory) is a finding. Limits are tightened so hostile declared sizes
// are refused well inside libFuzzer's -rss_limit_mb.
#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/load_error.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cullkit::GltfLoadOptions options;
  options.max_file_bytes = 1u << 24;
  options.max_triangles = 1u << 20;
  options.max_nodes = 1u << 16;
  try {
    // No base directory: relative URIs resolve nowhere useful, so loads stay in memory.
    const cullkit::Scene scene =
        cullkit::load_gltf_from_memory(data, size, "/nonexistent-cullkit-fuzz", "fuzz.gltf", options);
    // Loaded scenes must be internally consistent.
    for (cullkit::NodeId n = 0; n < scene.graph.size(); ++n) {
      const cullkit::NodeId p = scene.graph.parent(n);
      if (p != cullkit::invalid_node && p >= n) std::abort();
      const std::int32_t m = scene.graph.mesh(n);
      if (m != cullkit::no_mesh && (m < 0 || static_cast<std::size_t>(m) >= scene.meshes.size())) std::abort();
    }
    for (const auto& mesh : scene.meshes) {
      for (const auto& prim : mesh.primitives) {
        for (const std::uint32_t i : prim.indices) {
          if (i >= prim.positions.size()) std::abort();
        }
        for (const auto& v : prim.positions) {
          if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) std::abort();
        }
      }
    }
  } catch (const cullkit::LoadError&) {
    // Refused with a message: the expected outcome for malformed input.
  }
  return 0;
}
