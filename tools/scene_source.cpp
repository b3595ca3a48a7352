// Scene sources for the tools.
#include "scene_source.hpp"

#include <cullkit/scene/load_error.hpp>
#include <cullkit/scene/open_scene.hpp>

#include <filesystem>
#include <stdexcept>

namespace cullkit::cli {

namespace {

/// The program's glTF load options (one process, one command: set once by main()).
GltfLoadOptions& load_options() {
  static GltfLoadOptions options;
  return options;
}

}  // namespace

void set_scene_load_options(const GltfLoadOptions& options) {
  load_options() = options;
}

Scene open_scene_source(const std::string& source) {
  if (source.rfind("gen:", 0) != 0 && !std::filesystem::exists(source)) {
    throw LoadError(source, "", "no such file (generated scenes are written gen:NAME:key=value,...)");
  }
  try {
    if (source.rfind("gen:", 0) == 0) return open_scene(source);
    Scene scene = load_gltf(std::filesystem::path(source), load_options());
    scene.graph.update();
    return scene;
  } catch (const LoadError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throw LoadError(source, "", e.what());
  }
}

std::string scene_label(const std::string& source) {
  if (source.rfind("gen:", 0) == 0) return source.substr(4);
  return std::filesystem::path(source).stem().string();
}

}  // namespace cullkit::cli
