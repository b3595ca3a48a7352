#pragma once
// Opening the SCENE argument of the tools: "gen:NAME:key=value,..." generates, anything else is
// a glTF file. Errors become one-line messages and exit code 1 in main().
#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/scene.hpp>

#include <string>

namespace cullkit::cli {

/// Sets the glTF load options every later open_scene_source() uses (main() sets them once from
/// the program-wide flags --allow-outside-uris and --no-memory-budget).
void set_scene_load_options(const GltfLoadOptions& options);
/// Opens a scene source (LoadError on failure, caught by main() as exit 1).
[[nodiscard]] Scene open_scene_source(const std::string& source);
/// A short label for tables and file names: the generator spec, or the file's stem.
[[nodiscard]] std::string scene_label(const std::string& source);

}  // namespace cullkit::cli
