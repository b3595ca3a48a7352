// Culler::build's input checks: everything that would otherwise abort inside meshoptimizer or
// turn silently into an empty (never visible) object is refused with std::invalid_argument
// naming the node or mesh and what is wrong.
#include "culler_impl.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace cullkit::detail {
namespace {

std::string node_label(const SceneGraph& g, NodeId n) {
  std::string s = "node " + std::to_string(n);
  if (!g.name(n).empty()) s += " ('" + g.name(n) + "')";
  return s;
}

std::string vec_text(const glm::vec3& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%g, %g, %g)", static_cast<double>(v.x), static_cast<double>(v.y),
                static_cast<double>(v.z));
  return buf;
}

bool finite(const glm::mat4& m) noexcept {
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) {
      if (!std::isfinite(m[c][r])) return false;
    }
  }
  return true;
}

// Checks one primitive of a used mesh; `user` is a node instancing it (for the message).
void check_primitive(const Scene& scene, std::size_t m, std::size_t p, NodeId user) {
  const Primitive& prim = scene.meshes[m].primitives[p];
  const auto where = [&] {
    std::string s = "mesh " + std::to_string(m);
    if (!scene.meshes[m].name.empty()) s += " ('" + scene.meshes[m].name + "')";
    return s + " primitive " + std::to_string(p) + " (used by " + node_label(scene.graph, user) + ")";
  };
  if (prim.indices.size() % 3 != 0) {
    throw std::invalid_argument(where() + ": " + std::to_string(prim.indices.size()) +
                                " indices is not a whole number of triangles");
  }
  for (std::size_t v = 0; v < prim.positions.size(); ++v) {
    const glm::vec3& q = prim.positions[v];
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z)) {
      throw std::invalid_argument(where() + ": vertex " + std::to_string(v) + " position " + vec_text(q) +
                                  " is not finite");
    }
  }
  for (std::size_t i = 0; i < prim.indices.size(); ++i) {
    if (prim.indices[i] >= prim.positions.size()) {
      throw std::invalid_argument(where() + ": index " + std::to_string(i) + " = " +
                                  std::to_string(prim.indices[i]) + " is out of range (" +
                                  std::to_string(prim.positions.size()) + " vertices)");
    }
  }
}

}  // namespace

void check_scene(const Scene& scene) {
  const SceneGraph& g = scene.graph;
  if (g.needs_update()) {
    throw std::invalid_argument(
        "the scene graph needs SceneGraph::update(): " + node_label(g, g.first_dirty_node()) +
        " was added or moved (or its mesh bounds changed) since the last update()");
  }
  std::vector<std::uint8_t> checked(scene.meshes.size(), 0);
  for (NodeId n = 0; n < g.size(); ++n) {
    const std::int32_t mi = g.mesh(n);
    if (mi == no_mesh) continue;
    if (mi < 0 || static_cast<std::size_t>(mi) >= scene.meshes.size()) {
      throw std::invalid_argument(node_label(g, n) + " refers to mesh " + std::to_string(mi) +
                                  ", but the scene has " + std::to_string(scene.meshes.size()) +
                                  " meshes (nodes must refer to Scene::meshes)");
    }
    if (!finite(g.world(n))) {
      throw std::invalid_argument(node_label(g, n) + ": world matrix is not finite (translation " +
                                  vec_text(glm::vec3(g.world(n)[3])) +
                                  "); check its and its ancestors' local transforms");
    }
    const auto m = static_cast<std::size_t>(mi);
    if (checked[m] != 0) continue;
    checked[m] = 1;
    for (std::size_t p = 0; p < scene.meshes[m].primitives.size(); ++p) check_primitive(scene, m, p, n);
  }
}

}  // namespace cullkit::detail
