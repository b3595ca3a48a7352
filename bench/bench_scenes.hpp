#pragma once
// Benchmark support (not installed): the large triangle scene the spatial and build-rate
// benchmarks share, loaded once per process.
#include <cullkit/oracle/embree_scene.hpp>
#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/scene_generators.hpp>

#include <exception>
#include <memory>
#include <string>

#include "test_data.hpp"

namespace cullkit::bench {

/// The flattened triangles of a large scene, held by the EmbreeScene that owns the arrays.
struct LargeTriangleScene {
  std::unique_ptr<EmbreeScene> oracle;  ///< Flattened triangles (and Embree's own BVH over them).
  std::string name;                     ///< Which scene it is, for benchmark labels.
};

/// The 1.04M triangles of the shared MetalRoughSpheresNoTextures, or a generated 20k-building
/// city where the shared data is absent or fails to load.
inline const LargeTriangleScene& large_triangle_scene() {
  static const LargeTriangleScene s = [] {
    LargeTriangleScene out;
    Scene scene;
    if (const auto dir = test::shared_data_dir()) {
      try {
        scene = load_gltf(*dir / "scenes/MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.gltf");
        out.name = "MetalRoughSpheresNoTextures";
      } catch (const std::exception&) {
      }
    }
    if (out.name.empty()) {
      scene = generate_city(CityParams{20000, 1});
      out.name = "gen:city:n=20000";
    }
    out.oracle = std::make_unique<EmbreeScene>(EmbreeScene::from_scene(scene));
    return out;
  }();
  return s;
}

}  // namespace cullkit::bench
