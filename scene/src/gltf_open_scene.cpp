// open_scene(): a generator spec or a glTF file (part of cullkit::gltf, since it loads glTF).
#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/open_scene.hpp>
#include <cullkit/scene/scene_generators.hpp>

#include <filesystem>
#include <string>

namespace cullkit {

Scene open_scene(std::string_view source) {
  if (source.starts_with("gen:")) return generate_scene(source);
  Scene scene = load_gltf(std::filesystem::path(std::string(source)));
  scene.graph.update();
  return scene;
}

}  // namespace cullkit
