#pragma once
// The camera-path JSON file format (docs/cli.md, "Path files") and default paths through scenes.
#include <cullkit/raster/camera_path.hpp>
#include <cullkit/scene/scene.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <stdexcept>
#include <string>

namespace cullkit::cli {

/// A path file could not be read; what() is "FILE: reason" (one line).
class PathFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The JSON document of a path: format tag, version, spline, look rule, waypoints, length.
[[nodiscard]] nlohmann::json path_to_json(const CameraPathDesc& desc, float length);
/// Parses a path document; throws PathFileError naming `source` and the bad field.
[[nodiscard]] CameraPathDesc path_from_json(const nlohmann::json& j, const std::string& source);
/// Reads a path file; throws PathFileError ("FILE: reason").
[[nodiscard]] CameraPathDesc read_path_file(const std::filesystem::path& file);
/// Writes a path file (pretty JSON); throws PathFileError when it cannot be written.
void write_path_file(const CameraPathDesc& desc, const std::filesystem::path& file);

/// World box of every mesh instance (from the graph's subtree boxes of the roots: O(nodes)).
[[nodiscard]] Aabb scene_bounds(const Scene& scene);
/// An orbit outside the scene's bounds looking at their centre (closed C2 spline, 8 waypoints).
[[nodiscard]] CameraPathDesc orbit_path(const Aabb& bounds, float fovy_degrees = 60.0f);
/// A walk through the cells and portals (rooms scenes): the longest shortest path of the cell
/// graph, room centre -> doorway -> room centre at eye height, looking along the direction of
/// travel. Falls back to orbit_path() when the scene has fewer than two connected cells.
[[nodiscard]] CameraPathDesc walk_path(const Scene& scene, float fovy_degrees = 70.0f);
/// walk_path() for scenes with portals, orbit_path() otherwise.
[[nodiscard]] CameraPathDesc default_path(const Scene& scene);

}  // namespace cullkit::cli
