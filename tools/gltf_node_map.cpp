// NodeId -> glTF node index, replayed from the file's JSON (gltf_node_map.hpp).
#include "gltf_node_map.hpp"

#include <nlohmann/json.hpp>

#include <cstring>
#include <deque>
#include <fstream>
#include <iterator>

namespace cullkit::cli {
namespace {

// The glTF JSON of a .gltf or .glb file (only the JSON chunk of a .glb is read).
bool read_gltf_json(const std::string& file, nlohmann::json& out, std::string& reason) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    reason = "cannot open";
    return false;
  }
  char header[20];
  in.read(header, sizeof header);
  std::string text;
  if (in.gcount() == sizeof header && std::memcmp(header, "glTF", 4) == 0) {
    std::uint32_t length = 0;
    std::memcpy(&length, header + 12, 4);  // glb is little-endian, like every target we build for
    if (std::memcmp(header + 16, "JSON", 4) != 0) {
      reason = "first GLB chunk is not JSON";
      return false;
    }
    text.resize(length);
    in.read(text.data(), static_cast<std::streamsize>(length));
    if (static_cast<std::uint32_t>(in.gcount()) != length) {
      reason = "truncated GLB JSON chunk";
      return false;
    }
  } else {
    in.clear();
    in.seekg(0);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  out = nlohmann::json::parse(text, nullptr, false);
  if (out.is_discarded() || !out.is_object()) {
    reason = "JSON does not parse";
    return false;
  }
  return true;
}

// Number of instance child nodes the loader adds for a node (0 without the extension).
std::size_t instance_count(const nlohmann::json& gltf, const nlohmann::json& node) {
  if (!node.contains("mesh") || !node.contains("extensions")) return 0;
  if (node.contains("extras") && node["extras"].is_object() && node["extras"].contains("cullkit_portal")) {
    return 0;  // portals carry no mesh, so no instances either
  }
  const auto& ext = node["extensions"];
  if (!ext.is_object() || !ext.contains("EXT_mesh_gpu_instancing")) return 0;
  const auto& attrs = ext["EXT_mesh_gpu_instancing"].value("attributes", nlohmann::json::object());
  for (const char* name : {"TRANSLATION", "ROTATION", "SCALE"}) {
    if (!attrs.contains(name) || !attrs[name].is_number_integer()) continue;
    const auto a = attrs[name].get<std::size_t>();
    const auto& accessors = gltf.value("accessors", nlohmann::json::array());
    if (a < accessors.size()) return accessors[a].value("count", std::size_t{0});
  }
  return 0;
}

}  // namespace

GltfNodeMap::GltfNodeMap(const std::string& source, const Scene& scene) {
  const std::size_t n = scene.graph.size();
  node_.assign(n, -1);
  camera_.assign(n, -1);
  if (source.rfind("gen:", 0) == 0) {
    for (std::size_t i = 0; i < n; ++i) node_[i] = static_cast<std::int64_t>(i);
    available_ = true;
    return;
  }
  nlohmann::json gltf;
  if (!read_gltf_json(source, gltf, reason_)) return;
  try {
    replay(gltf, scene);
  } catch (const nlohmann::json::exception&) {
    // The loader accepted the file, so this is JSON the replay does not model: report no map.
    reason_ = "unexpected JSON shape";
    available_ = false;
  }
}

void GltfNodeMap::replay(const nlohmann::json& gltf, const Scene& scene) {
  const std::size_t n = scene.graph.size();
  const auto& nodes = gltf.value("nodes", nlohmann::json::array());
  const auto& scenes = gltf.value("scenes", nlohmann::json::array());
  std::size_t chosen = gltf.value("scene", std::size_t{0});
  if (scenes.empty() || chosen >= scenes.size()) {
    reason_ = "no scene to replay";
    available_ = n == 0;
    return;
  }
  // Breadth-first from the roots, as the loader does: parents before children, instances right
  // after the node that carries them.
  std::deque<std::pair<std::size_t, NodeId>> queue;
  for (const auto& r : scenes[chosen].value("nodes", nlohmann::json::array())) {
    queue.emplace_back(r.get<std::size_t>(), invalid_node);
  }
  NodeId next = 0;
  while (!queue.empty()) {
    const auto [g, parent] = queue.front();
    queue.pop_front();
    if (g >= nodes.size() || next >= n || scene.graph.parent(next) != parent ||
        scene.graph.name(next) != nodes[g].value("name", std::string())) {
      reason_ = "node order does not match the loaded graph";
      return;
    }
    const NodeId id = next++;
    node_[id] = static_cast<std::int64_t>(g);
    camera_[id] = nodes[g].value("camera", std::int64_t{-1});
    for (std::size_t k = instance_count(gltf, nodes[g]); k > 0 && next < n; --k) {
      node_[next++] = static_cast<std::int64_t>(g);
    }
    for (const auto& c : nodes[g].value("children", nlohmann::json::array())) {
      queue.emplace_back(c.get<std::size_t>(), id);
    }
  }
  // Skinned meshes sit on root nodes the loader appends (docs/animation.md): they map to the
  // glTF node that carries the skin.
  for (const DeformedMesh& d : scene.animation.deformed) {
    if (d.skin < 0) continue;
    if (d.node != next || d.source >= next) break;
    node_[next++] = node_[d.source];
  }
  if (next != n) {
    reason_ = "node count does not match the loaded graph";
    return;
  }
  available_ = true;
}

std::int64_t GltfNodeMap::node_index(NodeId node) const noexcept {
  return available_ && node < node_.size() ? node_[node] : -1;
}

std::int64_t GltfNodeMap::camera_index(NodeId node) const noexcept {
  return available_ && node < camera_.size() ? camera_[node] : -1;
}

}  // namespace cullkit::cli
