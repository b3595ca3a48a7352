#pragma once
// Which glTF node each scene-graph node came from, so tools can report objects by the file's
// own node indices (an independent renderer's ID buffer speaks in those) and pick the file's
// cameras by their glTF index. The loader numbers nodes breadth-first from the scene's roots and
// expands EXT_mesh_gpu_instancing into child nodes; this map replays that order from the file's
// JSON and checks it against the loaded graph (names, parents, count) before trusting it.
#include <cullkit/scene/scene.hpp>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace cullkit::cli {

/// NodeId -> glTF node index (and glTF camera index) for one scene source.
class GltfNodeMap {
 public:
  /// Builds the map for `source`: a glTF file (replayed from its JSON), or a generated scene
  /// (`gen:...`), whose glTF node indices are those `cullkit gen` writes: NodeId n is node n.
  /// When the replay does not match the loaded graph the map is unavailable (available() false).
  GltfNodeMap(const std::string& source, const Scene& scene);
  /// True when node indices can be reported.
  [[nodiscard]] bool available() const noexcept { return available_; }
  /// glTF node index of a graph node (-1 when unknown). Instances of EXT_mesh_gpu_instancing
  /// report the node that carries the extension.
  [[nodiscard]] std::int64_t node_index(NodeId node) const noexcept;
  /// glTF `cameras` index used by the glTF node behind `node` (-1 when none or unknown).
  [[nodiscard]] std::int64_t camera_index(NodeId node) const noexcept;
  /// Why the map is unavailable ("" when it is available).
  [[nodiscard]] const std::string& reason() const noexcept { return reason_; }

 private:
  // Replays the loader's node order over the file's JSON (throws nlohmann::json::exception).
  void replay(const nlohmann::json& gltf, const Scene& scene);
  bool available_{false};
  std::vector<std::int64_t> node_;
  std::vector<std::int64_t> camera_;
  std::string reason_;
};

}  // namespace cullkit::cli
