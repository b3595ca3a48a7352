// Scene: mesh registration (local bounds + topology flags) and the statistics of `cullkit info`.
#include <cullkit/scene/scene.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <stdexcept>
#include <string>

namespace cullkit {

std::int32_t Scene::add_mesh(Mesh mesh) {
  if (graph.mesh_count() != meshes.size()) {
    throw std::logic_error("Scene::add_mesh: graph has " + std::to_string(graph.mesh_count()) +
                           " mesh bounds but the scene " + std::to_string(meshes.size()) + " meshes");
  }
  std::size_t total = 0;
  for (const Primitive& p : mesh.primitives) total += p.positions.size();
  std::vector<glm::vec3> points;
  points.reserve(total);
  for (Primitive& p : mesh.primitives) {
    points.insert(points.end(), p.positions.begin(), p.positions.end());
    update_topology(p);
  }
  const BoundingVolumes local = bounding_volumes(points);
  meshes.push_back(std::move(mesh));
  const std::int32_t id = graph.add_mesh_bounds(local);
  return id;
}

std::vector<NodeId> Scene::mesh_instances() const {
  std::vector<NodeId> out;
  const std::span<const std::int32_t> m = graph.meshes();
  out.reserve(static_cast<std::size_t>(
      std::count_if(m.begin(), m.end(), [](std::int32_t v) { return v != no_mesh; })));
  for (std::size_t i = 0; i < m.size(); ++i) {
    if (m[i] != no_mesh) out.push_back(static_cast<NodeId>(i));
  }
  return out;
}

namespace {

/// Distinct vertex positions of a mesh: the exact box of an affine image only depends on them.
std::vector<glm::vec3> distinct_positions(const Mesh& mesh) {
  std::vector<glm::vec3> pts;
  for (const Primitive& p : mesh.primitives) pts.insert(pts.end(), p.positions.begin(), p.positions.end());
  auto key = [](const glm::vec3& v) {
    return std::array<std::uint32_t, 3>{std::bit_cast<std::uint32_t>(v.x), std::bit_cast<std::uint32_t>(v.y),
                                        std::bit_cast<std::uint32_t>(v.z)};
  };
  std::sort(pts.begin(), pts.end(), [&](const glm::vec3& a, const glm::vec3& b) { return key(a) < key(b); });
  pts.erase(std::unique(pts.begin(), pts.end(),
                        [&](const glm::vec3& a, const glm::vec3& b) { return key(a) == key(b); }),
            pts.end());
  return pts;
}

}  // namespace

SceneStats compute_stats(const Scene& scene) {
  SceneStats s;
  s.nodes = scene.graph.size();
  s.meshes = scene.meshes.size();
  // Deformed instances' copies of a mesh and skinned meshes' appended root nodes are not the file's.
  std::vector<bool> copy(scene.meshes.size(), false);
  for (const DeformedMesh& d : scene.animation.deformed) {
    if (d.mesh != d.source_mesh && d.mesh >= 0 && static_cast<std::size_t>(d.mesh) < copy.size()) {
      copy[static_cast<std::size_t>(d.mesh)] = true;
      --s.meshes;
    }
    if (d.skin >= 0 && d.node != d.source) --s.nodes;
  }
  std::vector<std::vector<glm::vec3>> unique(scene.meshes.size());
  for (std::size_t m = 0; m < scene.meshes.size(); ++m) {
    const Mesh& mesh = scene.meshes[m];
    unique[m] = distinct_positions(mesh);
    if (copy[m]) continue;
    s.primitives += mesh.primitives.size();
    s.vertices += mesh.vertex_count();
    s.mesh_triangles += mesh.triangle_count();
    if (mesh.closed()) ++s.closed_meshes;
  }
  const std::span<const std::int32_t> mesh_of = scene.graph.meshes();
  // Use the graph's world matrices when they are current, else recompute them (parents first).
  std::vector<glm::mat4> fresh;
  if (scene.graph.needs_update()) {
    fresh.resize(scene.graph.size());
    for (NodeId n = 0; n < scene.graph.size(); ++n) {
      const glm::mat4 local = scene.graph.local(n).to_matrix();
      const NodeId p = scene.graph.parent(n);
      fresh[n] = p == invalid_node ? local : fresh[p] * local;
    }
  }
  for (std::size_t n = 0; n < mesh_of.size(); ++n) {
    const std::int32_t m = mesh_of[n];
    if (m == no_mesh || static_cast<std::size_t>(m) >= scene.meshes.size()) continue;
    ++s.mesh_nodes;
    s.scene_triangles += scene.meshes[static_cast<std::size_t>(m)].triangle_count();
    const glm::mat4& w = fresh.empty() ? scene.graph.world(static_cast<NodeId>(n)) : fresh[n];
    for (const glm::vec3& p : unique[static_cast<std::size_t>(m)]) {
      s.bounds.expand(glm::vec3(w * glm::vec4(p, 1.0f)));
    }
  }
  return s;
}

}  // namespace cullkit
