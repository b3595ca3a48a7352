#pragma once
// The invariants every scene the glTF loader returns must hold, shared by the fuzzers: parents
// precede children, mesh references resolve, indices are below the vertex count, positions are
// finite. A violation aborts (a libFuzzer finding).
#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/scene.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>

namespace cullkit::fuzz {

/// Aborts unless `scene` is internally consistent.
inline void check_scene(const Scene& scene) {
  for (NodeId n = 0; n < scene.graph.size(); ++n) {
    const NodeId p = scene.graph.parent(n);
    if (p != invalid_node && p >= n) std::abort();
    const std::int32_t m = scene.graph.mesh(n);
    if (m != no_mesh && (m < 0 || static_cast<std::size_t>(m) >= scene.meshes.size())) std::abort();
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
}

/// Tight limits so hostile declared sizes are refused well inside libFuzzer's -rss_limit_mb.
inline GltfLoadOptions fuzz_options() {
  GltfLoadOptions options;
  options.max_file_bytes = 1u << 24;
  options.max_triangles = 1u << 20;
  options.max_nodes = 1u << 16;
  return options;
}

}  // namespace cullkit::fuzz
