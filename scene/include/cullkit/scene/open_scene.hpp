#pragma once
// open_scene(): one entry point for generated and glTF scenes. Part of cullkit::gltf (it loads
// glTF), not cullkit::scene: link cullkit::gltf or cullkit::cullkit to call it; a program on
// cullkit::scene alone calls generate_scene() (<cullkit/scene/scene_generators.hpp>).
#include <cullkit/scene/scene.hpp>

#include <string_view>

namespace cullkit {

/// Opens "gen:NAME:..." through generate_scene() and anything else as a glTF file (.gltf/.glb,
/// load_gltf() with default options, graph updated). Throws LoadError naming what is wrong.
[[nodiscard]] Scene open_scene(std::string_view source);

}  // namespace cullkit
