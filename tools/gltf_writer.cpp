// Scene -> glTF 2.0 through tinygltf.
#include "gltf_writer.hpp"

#include <tiny_gltf.h>

#include <cstring>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <tuple>

namespace cullkit::cli {
namespace {

using tinygltf::Value;

Value vec_value(const glm::vec3& v) {
  return Value(Value::Array{Value(static_cast<double>(v.x)), Value(static_cast<double>(v.y)),
                            Value(static_cast<double>(v.z))});
}

// Appends bytes to the single buffer (4-byte aligned) and returns a buffer view index.
int add_view(tinygltf::Model& m, const void* data, std::size_t bytes, int target) {
  auto& buf = m.buffers[0].data;
  while (buf.size() % 4 != 0) buf.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = buf.size();
  view.byteLength = bytes;
  view.target = target;
  const auto* p = static_cast<const unsigned char*>(data);
  buf.insert(buf.end(), p, p + bytes);
  m.bufferViews.push_back(view);
  return static_cast<int>(m.bufferViews.size() - 1);
}

int add_vec3_accessor(tinygltf::Model& m, const std::vector<glm::vec3>& v, bool with_bounds) {
  tinygltf::Accessor a;
  a.bufferView = add_view(m, v.data(), v.size() * sizeof(glm::vec3), TINYGLTF_TARGET_ARRAY_BUFFER);
  a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  a.type = TINYGLTF_TYPE_VEC3;
  a.count = v.size();
  if (with_bounds) {
    glm::vec3 lo(INFINITY);
    glm::vec3 hi(-INFINITY);
    for (const glm::vec3& p : v) {
      lo = glm::min(lo, p);
      hi = glm::max(hi, p);
    }
    a.minValues = {lo.x, lo.y, lo.z};
    a.maxValues = {hi.x, hi.y, hi.z};
  }
  m.accessors.push_back(a);
  return static_cast<int>(m.accessors.size() - 1);
}

std::string cell_name(const Scene& scene, std::size_t i) {
  const std::string& n = scene.cells[i].name;
  return n.empty() ? "cell_" + std::to_string(i) : n;
}

}  // namespace

GltfWriteStats write_gltf(const Scene& scene, const std::filesystem::path& file) {
  const std::string ext = file.extension().string();
  const bool binary = ext == ".glb";
  if (!binary && ext != ".gltf")
    throw std::runtime_error(file.string() + ": output must end in .glb or .gltf");
  tinygltf::Model m;
  m.asset.version = "2.0";
  m.asset.generator = "cullkit gen";
  m.buffers.resize(1);
  if (!binary) m.buffers[0].uri = file.stem().string() + ".bin";

  std::map<std::tuple<float, float, float, float, bool>, int> materials;
  for (const Mesh& mesh : scene.meshes) {
    tinygltf::Mesh gm;
    gm.name = mesh.name;
    for (const Primitive& p : mesh.primitives) {
      tinygltf::Primitive gp;
      gp.mode = TINYGLTF_MODE_TRIANGLES;
      gp.attributes["POSITION"] = add_vec3_accessor(m, p.positions, true);
      if (!p.normals.empty() && p.normals.size() == p.positions.size()) {
        gp.attributes["NORMAL"] = add_vec3_accessor(m, p.normals, false);
      }
      tinygltf::Accessor idx;
      idx.bufferView = add_view(m, p.indices.data(), p.indices.size() * sizeof(std::uint32_t),
                                TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
      idx.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
      idx.type = TINYGLTF_TYPE_SCALAR;
      idx.count = p.indices.size();
      m.accessors.push_back(idx);
      gp.indices = static_cast<int>(m.accessors.size() - 1);
      const auto key =
          std::make_tuple(p.base_color.r, p.base_color.g, p.base_color.b, p.base_color.a, p.double_sided);
      auto it = materials.find(key);
      if (it == materials.end()) {
        tinygltf::Material mat;
        mat.name = "material_" + std::to_string(m.materials.size());
        mat.pbrMetallicRoughness.baseColorFactor = {p.base_color.r, p.base_color.g, p.base_color.b,
                                                    p.base_color.a};
        mat.pbrMetallicRoughness.metallicFactor = 0.0;
        mat.doubleSided = p.double_sided;
        m.materials.push_back(mat);
        it = materials.emplace(key, static_cast<int>(m.materials.size() - 1)).first;
      }
      gp.material = it->second;
      gm.primitives.push_back(std::move(gp));
    }
    m.meshes.push_back(std::move(gm));
  }

  const SceneGraph& g = scene.graph;
  m.nodes.resize(g.size());
  tinygltf::Scene gs;
  for (NodeId n = 0; n < g.size(); ++n) {
    tinygltf::Node& node = m.nodes[n];
    node.name = g.name(n);
    node.mesh = g.mesh(n);
    const LocalTransform& t = g.local(n);
    if (t.use_matrix) {
      const float* f = &t.matrix[0][0];
      node.matrix.assign(f, f + 16);  // glTF matrices are column-major like GLM
    } else {
      if (t.translation != glm::vec3(0.0f))
        node.translation = {t.translation.x, t.translation.y, t.translation.z};
      if (t.rotation != glm::quat(1.0f, 0.0f, 0.0f, 0.0f)) {
        node.rotation = {t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w};
      }
      if (t.scale != glm::vec3(1.0f)) node.scale = {t.scale.x, t.scale.y, t.scale.z};
    }
    if (g.parent(n) == invalid_node) {
      gs.nodes.push_back(static_cast<int>(n));
    } else {
      m.nodes[g.parent(n)].children.push_back(static_cast<int>(n));
    }
  }

  // Cells: tag the highest node whose mesh nodes are exactly the cell's (a room group), else each
  // mesh node of the cell; explicit bounds keep the cell region exact either way.
  std::vector<std::int64_t> node_cell(g.size(), -1);
  for (std::size_t c = 0; c < scene.cells.size(); ++c) {
    for (NodeId n : scene.cells[c].nodes) {
      if (n >= g.size())
        throw std::runtime_error(file.string() + ": cell " + std::to_string(c) + " names node " +
                                 std::to_string(n) + " which does not exist");
      node_cell[n] = static_cast<std::int64_t>(c);
    }
  }
  // subtree_cell[n]: the one cell all mesh nodes of n's subtree belong to, -1 none, -2 mixed.
  std::vector<std::int64_t> subtree_cell(g.size(), -1);
  std::vector<std::uint8_t> has_unassigned(g.size(), 0);
  for (NodeId n = static_cast<NodeId>(g.size()); n-- > 0;) {
    if (g.mesh(n) != no_mesh) {
      if (node_cell[n] < 0) has_unassigned[n] = 1;
      auto& s = subtree_cell[n];
      s = s == -1 ? node_cell[n] : (s == node_cell[n] ? s : -2);
    }
    const NodeId p = g.parent(n);
    if (p == invalid_node) continue;
    has_unassigned[p] |= has_unassigned[n];
    auto& ps = subtree_cell[p];
    const auto cs = subtree_cell[n];
    if (cs == -1) continue;
    ps = ps == -1 ? cs : (ps == cs ? ps : -2);
  }
  // The loader reads a cell box in the tagged node's space and unions the boxes of every node
  // tagged with the same name. Tagged member nodes carry a one-point box at the cell's centre
  // (exact under any node transform, and inside the cell); one extra root node per cell, with
  // the identity transform and no mesh, carries the exact world box. The union is the cell.
  auto tag = [&](NodeId n, std::size_t c, bool region) {
    Value::Object extras;
    extras["cullkit_cell"] = Value(cell_name(scene, c));
    const Aabb& b = scene.cells[c].bounds;
    if (!b.empty()) {
      const glm::vec3 lo = region ? b.min : glm::vec3(glm::inverse(g.world(n)) * glm::vec4(b.center(), 1.0f));
      const glm::vec3 hi = region ? b.max : lo;
      extras["cullkit_cell_min"] = vec_value(lo);
      extras["cullkit_cell_max"] = vec_value(hi);
    }
    m.nodes[n].extras = Value(std::move(extras));
  };
  for (NodeId n = 0; n < g.size(); ++n) {
    const auto c = subtree_cell[n];
    if (c < 0 || has_unassigned[n]) continue;
    const NodeId p = g.parent(n);
    const bool parent_same = p != invalid_node && subtree_cell[p] == c && !has_unassigned[p];
    if (parent_same) continue;  // an ancestor carries the tag
    tag(n, static_cast<std::size_t>(c), false);
  }
  for (std::size_t c = 0; c < scene.cells.size(); ++c) {
    tinygltf::Node node;
    node.name = "cell_region_" + std::to_string(c);
    m.nodes.push_back(node);
    gs.nodes.push_back(static_cast<int>(m.nodes.size() - 1));
    tag(static_cast<NodeId>(m.nodes.size() - 1), c, true);
  }
  for (std::size_t p = 0; p < scene.portals.size(); ++p) {
    const Portal& portal = scene.portals[p];
    if (portal.cells[0] >= scene.cells.size() || portal.cells[1] >= scene.cells.size()) {
      throw std::runtime_error(file.string() + ": portal " + std::to_string(p) +
                               " joins a cell that does not exist");
    }
    tinygltf::Node node;
    node.name = "portal_" + std::to_string(p);
    Value::Object extras;
    extras["cullkit_portal"] = Value(
        Value::Array{Value(cell_name(scene, portal.cells[0])), Value(cell_name(scene, portal.cells[1]))});
    Value::Array quad;
    for (const glm::vec3& v : portal.polygon) quad.push_back(vec_value(v));
    extras["cullkit_portal_polygon"] = Value(std::move(quad));
    node.extras = Value(std::move(extras));
    m.nodes.push_back(std::move(node));
    gs.nodes.push_back(static_cast<int>(m.nodes.size() - 1));
  }
  m.scenes.push_back(std::move(gs));
  m.defaultScene = 0;
  if (m.buffers[0].data.empty()) m.buffers.clear();

  GltfWriteStats stats{m.nodes.size(), m.meshes.size(), m.buffers.empty() ? 0 : m.buffers[0].data.size()};
  // tinygltf does not report every stream failure (a missing directory), so check around it.
  const std::filesystem::path dir = file.has_parent_path() ? file.parent_path() : std::filesystem::path(".");
  if (!std::filesystem::is_directory(dir)) {
    throw std::runtime_error(file.string() + ": cannot write glTF (no directory " + dir.string() + ")");
  }
  tinygltf::TinyGLTF writer;
  std::error_code ec;
  if (!writer.WriteGltfSceneToFile(&m, file.string(), false, binary, !binary, binary) ||
      !std::filesystem::is_regular_file(file, ec) || std::filesystem::file_size(file, ec) == 0) {
    throw std::runtime_error(file.string() + ": cannot write glTF");
  }
  return stats;
}

}  // namespace cullkit::cli
