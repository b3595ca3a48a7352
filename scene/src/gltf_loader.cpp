// glTF 2.0 into a cullkit Scene: one Mesh per glTF mesh (triangle lists), graph nodes in
// breadth-first order from the chosen scene's roots (parents precede children), cameras on nodes,
// EXT_mesh_gpu_instancing expanded into child nodes. Stages: see gltf_internal.hpp.
#include "gltf_internal.hpp"

#include <cullkit/scene/gltf_loader.hpp>

#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <fstream>
#include <limits>
#include <system_error>

namespace cullkit {

namespace gltf_detail {
namespace {

constexpr const char* kInstancing = "EXT_mesh_gpu_instancing";

bool finite(const glm::vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

bool uses_extension(const tinygltf::Model& m, std::string_view name) {
  return std::find(m.extensionsUsed.begin(), m.extensionsUsed.end(), name) != m.extensionsUsed.end();
}

/// A unit quaternion from glTF [x, y, z, w]; non-unit ones are normalised with a warning.
glm::quat sanitized_rotation(double x, double y, double z, double w, const std::string& path,
                             LoadContext& ctx) {
  glm::dquat q(w, x, y, z);
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || !std::isfinite(w)) {
    ctx.fail(path, "rotation is not finite");
  }
  const double length = glm::length(q);
  if (length < 1e-12) {
    ctx.warn(path, "zero quaternion replaced by the identity");
    return glm::quat(1.0f, 0.0f, 0.0f, 0.0f);
  }
  if (std::abs(length - 1.0) > 1e-3) ctx.warn(path, "non-unit quaternion normalised");
  q /= length;
  return glm::quat(static_cast<float>(q.w), static_cast<float>(q.x), static_cast<float>(q.y),
                   static_cast<float>(q.z));
}

class SceneBuilder {
 public:
  SceneBuilder(const tinygltf::Model& model, const PreparedDocument& doc, LoadContext& ctx)
      : m_(model), doc_(doc), ctx_(ctx), reader_(model, doc, ctx) {}

  Scene build() {
    Scene scene;
    build_meshes(scene);
    build_nodes(scene);
    build_animation(m_, reader_, ctx_, node_ids_, scene);
    scene.graph.update_all();
    check_world_finite(scene);
    finish_animation(ctx_, scene);
    parse_cells_and_portals(m_, node_ids_, scene, ctx_);
    if (skipped_primitives_ > 0) {
      ctx_.warn("",
                std::to_string(skipped_primitives_) + " POINTS/LINES primitive(s) skipped (not triangles)");
    }
    scene.warnings = std::move(ctx_.warnings);
    return scene;
  }

 private:
  /// Charges `values` read values against the load's budget (before they are allocated).
  void charge(std::uint64_t values, const std::string& path) {
    read_values_ += values;
    if (read_values_ > ctx_.options.max_triangles * 12ull) {
      ctx_.fail(path, "the scene's data exceeds the loader's limit (max_triangles = " +
                          std::to_string(ctx_.options.max_triangles) + ")");
    }
  }

  void build_meshes(Scene& scene) {
    scene.meshes.reserve(m_.meshes.size());
    for (std::size_t mi = 0; mi < m_.meshes.size(); ++mi) {
      Mesh mesh;
      mesh.name = m_.meshes[mi].name;
      for (std::size_t pi = 0; pi < m_.meshes[mi].primitives.size(); ++pi) {
        const std::string path = json_path("meshes", mi) + "." + json_path("primitives", pi);
        Primitive prim;
        if (build_primitive(static_cast<int>(mi), static_cast<int>(pi), path, prim)) {
          mesh.primitives.push_back(std::move(prim));
        }
      }
      std::uint64_t vertices = 0;
      for (const Primitive& p : mesh.primitives) vertices += p.positions.size();
      ctx_.charge(vertices * sizeof(glm::vec3), json_path("meshes", mi), "the mesh's bounding volumes");
      const std::int32_t index = scene.add_mesh(std::move(mesh));
      if (index != static_cast<std::int32_t>(mi)) ctx_.fail("", "internal: mesh index mismatch");
    }
  }

  bool build_primitive(int mi, int pi, const std::string& path, Primitive& out) {
    const tinygltf::Primitive& prim =
        m_.meshes[static_cast<std::size_t>(mi)].primitives[static_cast<std::size_t>(pi)];
    if (prim.mode < TINYGLTF_MODE_TRIANGLES) {
      ++skipped_primitives_;
      return false;
    }
    if (prim.mode > TINYGLTF_MODE_TRIANGLE_FAN) return false;  // unknown mode: warned by the schema check
    const auto pos_it = prim.attributes.find("POSITION");
    if (pos_it == prim.attributes.end()) {
      ctx_.warn(path, "no POSITION attribute; primitive skipped");
      return false;
    }
    const tinygltf::Accessor& pos_acc = m_.accessors[static_cast<std::size_t>(pos_it->second)];
    const std::string pos_path = path + ".attributes.POSITION";
    charge(pos_acc.count * 3, pos_path);
    const std::vector<float> xyz = reader_.read_floats(pos_it->second, 3, pos_path);
    const std::size_t vertex_count = xyz.size() / 3;
    ctx_.charge(vertex_count * sizeof(glm::vec3), pos_path, "the primitive's positions");
    out.positions.resize(vertex_count);
    for (std::size_t v = 0; v < vertex_count; ++v) {
      out.positions[v] = glm::vec3(xyz[3 * v], xyz[3 * v + 1], xyz[3 * v + 2]);
      if (!finite(out.positions[v]))
        ctx_.fail(pos_path, "vertex " + std::to_string(v) + " is NaN or infinite");
    }
    if (pos_acc.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT &&
        !uses_extension(m_, "KHR_mesh_quantization")) {
      ctx_.warn(pos_path, "integer positions without KHR_mesh_quantization declared; read as quantized");
    }
    check_min_max(pos_acc, pos_path);

    if (const auto n_it = prim.attributes.find("NORMAL"); n_it != prim.attributes.end()) {
      read_normals(n_it->second, vertex_count, path + ".attributes.NORMAL", out);
    }

    std::vector<std::uint32_t> indices;
    int index_accessor = prim.indices;
    if (const auto it = doc_.detached_indices.find({mi, pi}); it != doc_.detached_indices.end()) {
      index_accessor = it->second;
    }
    const std::string index_path = path + ".indices";
    if (index_accessor >= 0) {
      charge(m_.accessors[static_cast<std::size_t>(index_accessor)].count, index_path);
      indices = reader_.read_uints(index_accessor, index_path);
      for (std::size_t k = 0; k < indices.size(); ++k) {
        if (indices[k] >= vertex_count) {
          ctx_.fail(index_path, "index " + std::to_string(indices[k]) + " at position " + std::to_string(k) +
                                    " is not below the vertex count " + std::to_string(vertex_count));
        }
      }
    } else {
      charge(vertex_count, index_path);
      ctx_.charge(vertex_count * sizeof(std::uint32_t), index_path, "the implicit indices 0..n-1");
      indices.resize(vertex_count);
      for (std::size_t k = 0; k < vertex_count; ++k) indices[k] = static_cast<std::uint32_t>(k);
    }

    if (prim.mode == TINYGLTF_MODE_TRIANGLES) {
      if (indices.size() % 3 != 0) {
        ctx_.warn(index_path,
                  std::to_string(indices.size()) + " indices are not a multiple of 3; extra ones ignored");
        indices.resize(indices.size() / 3 * 3);
      }
      out.indices = std::move(indices);
    } else {
      // A strip or fan of n indices becomes a list of up to 3 (n - 2).
      const std::uint64_t listed =
          indices.size() < 3 ? 0 : 3 * (static_cast<std::uint64_t>(indices.size()) - 2);
      ctx_.charge(listed * sizeof(std::uint32_t), index_path,
                  "expanding the strip or fan into a triangle list");
      out.indices = prim.mode == TINYGLTF_MODE_TRIANGLE_STRIP ? strip_to_list(indices) : fan_to_list(indices);
    }
    triangles_ += out.indices.size() / 3;
    if (triangles_ > ctx_.options.max_triangles) {
      ctx_.fail(path,
                "more than max_triangles = " + std::to_string(ctx_.options.max_triangles) + " triangles");
    }

    out.material = prim.material;
    if (prim.material >= 0) {
      const tinygltf::Material& mat = m_.materials[static_cast<std::size_t>(prim.material)];
      out.double_sided = mat.doubleSided;
      const auto& f = mat.pbrMetallicRoughness.baseColorFactor;
      if (f.size() == 4) {
        glm::vec4 c(static_cast<float>(f[0]), static_cast<float>(f[1]), static_cast<float>(f[2]),
                    static_cast<float>(f[3]));
        if (std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z) && std::isfinite(c.w)) {
          out.base_color = glm::clamp(c, glm::vec4(0.0f), glm::vec4(1.0f));
        } else {
          ctx_.warn(json_path("materials", static_cast<std::size_t>(prim.material)),
                    "baseColorFactor not finite");
        }
      }
    }
    return true;
  }

  /// glTF requires min/max on POSITION; bounds come from the data anyway (validate_model()
  /// compared declared min/max against it).
  void check_min_max(const tinygltf::Accessor& a, const std::string& path) {
    if (a.minValues.size() != 3 || a.maxValues.size() != 3) {
      ctx_.warn(path, "POSITION accessor has no min/max (bounds computed from the data)");
    }
  }

  void read_normals(int accessor, std::size_t vertex_count, const std::string& path, Primitive& out) {
    const tinygltf::Accessor& a = m_.accessors[static_cast<std::size_t>(accessor)];
    if (a.type != TINYGLTF_TYPE_VEC3 || a.count != vertex_count) {
      ctx_.warn(path, "not VEC3 with one normal per vertex; normals ignored");
      return;
    }
    charge(a.count * 3, path);
    const std::vector<float> n = reader_.read_floats(accessor, 3, path);
    ctx_.charge(vertex_count * sizeof(glm::vec3), path, "the primitive's normals");
    out.normals.resize(vertex_count);
    for (std::size_t v = 0; v < vertex_count; ++v) {
      out.normals[v] = glm::vec3(n[3 * v], n[3 * v + 1], n[3 * v + 2]);
      if (!finite(out.normals[v])) {
        ctx_.warn(path, "NaN or infinite normal; normals ignored");
        out.normals.clear();
        return;
      }
    }
  }

  /// Charges `nodes` graph nodes that each instance `mesh` (no_mesh: none) before they are added.
  void charge_nodes(const Scene& scene, std::uint64_t nodes, std::int32_t mesh, const std::string& path) {
    const std::uint64_t triangles =
        mesh >= 0 ? scene.meshes[static_cast<std::size_t>(mesh)].triangle_count() : std::uint64_t{0};
    const std::uint64_t per_node = kNodeBytes + triangles * kInstancedTriangleBytes;
    if (nodes > 0 && per_node > std::numeric_limits<std::uint64_t>::max() / nodes) {
      ctx_.fail(path, "the instanced scene's size overflows");
    }
    ctx_.charge(
        nodes * per_node, path,
        std::to_string(nodes) + " node(s) instancing " + std::to_string(triangles) + " triangles each");
  }

  /// Where graph node `id` came from, as a JSON path (instances name their node and number).
  std::string origin_path(NodeId id) const {
    if (id >= origin_.size() || origin_[id].first < 0) return "";
    std::string p = json_path("nodes", static_cast<std::size_t>(origin_[id].first));
    if (origin_[id].second >= 0) {
      p += std::string(".extensions.") + kInstancing + " (instance " + std::to_string(origin_[id].second) +
           ")";
    }
    return p;
  }

  /// After the graph update: every world matrix finite, every mesh node's world box finite
  /// (scales that multiply past float's range along a chain of nodes are refused here).
  void check_world_finite(const Scene& scene) const {
    const SceneGraph& g = scene.graph;
    // Transforms first: a non-finite world matrix is the cause of any non-finite box above it.
    for (NodeId n = 0; n < g.size(); ++n) {
      const glm::mat4& w = g.world(n);
      for (int c = 0; c < 4; ++c) {
        for (int r = 0; r < 4; ++r) {
          if (!std::isfinite(w[c][r])) {
            ctx_.fail(origin_path(n),
                      "the world transform is not finite (the scales and translations along "
                      "its chain of nodes exceed float's range)");
          }
        }
      }
    }
    // Bounds from the leaves up (children follow their parents): the node named is the deepest.
    for (auto n = static_cast<NodeId>(g.size()); n-- > 0;) {
      const Aabb& box = g.subtree_bounds(n).aabb;
      if (!box.empty() && (!finite(box.min) || !finite(box.max))) {
        ctx_.fail(origin_path(n), "the world bounds are not finite (coordinates exceed float's range)");
      }
    }
  }

  /// Records where graph node `id` came from (glTF node `g`, instance number or -1).
  void record_origin(NodeId id, int g, std::int64_t instance) {
    if (origin_.size() <= id) origin_.resize(static_cast<std::size_t>(id) + 1, {-1, -1});
    origin_[id] = {g, instance};
  }

  LocalTransform node_transform(const tinygltf::Node& node, const std::string& path) {
    const bool has_trs = !node.translation.empty() || !node.rotation.empty() || !node.scale.empty();
    if (node.matrix.size() == 16) {
      if (has_trs) ctx_.warn(path, "both matrix and TRS given; matrix used");
      glm::mat4 mat(1.0f);
      for (int c = 0; c < 4; ++c) {
        for (int r = 0; r < 4; ++r) {
          const float v = static_cast<float>(node.matrix[static_cast<std::size_t>(c * 4 + r)]);
          if (!std::isfinite(v)) ctx_.fail(path + ".matrix", "not finite (as 32-bit floats)");
          mat[c][r] = v;
        }
      }
      if (mat[0][3] != 0.0f || mat[1][3] != 0.0f || mat[2][3] != 0.0f || mat[3][3] != 1.0f) {
        ctx_.warn(path + ".matrix", "not affine (last row is not 0 0 0 1); last row reset");
        mat[0][3] = mat[1][3] = mat[2][3] = 0.0f;
        mat[3][3] = 1.0f;
      }
      return LocalTransform::from_matrix(mat);
    }
    glm::vec3 t(0.0f);
    glm::vec3 s(1.0f);
    glm::quat r(1.0f, 0.0f, 0.0f, 0.0f);
    if (node.translation.size() == 3) {
      t = glm::vec3(static_cast<float>(node.translation[0]), static_cast<float>(node.translation[1]),
                    static_cast<float>(node.translation[2]));
      if (!finite(t)) ctx_.fail(path + ".translation", "not finite (as 32-bit floats)");
    }
    if (node.scale.size() == 3) {
      s = glm::vec3(static_cast<float>(node.scale[0]), static_cast<float>(node.scale[1]),
                    static_cast<float>(node.scale[2]));
      if (!finite(s)) ctx_.fail(path + ".scale", "not finite (as 32-bit floats)");
    }
    if (node.rotation.size() == 4) {
      r = sanitized_rotation(node.rotation[0], node.rotation[1], node.rotation[2], node.rotation[3],
                             path + ".rotation", ctx_);
    }
    return LocalTransform::from_trs(t, r, s);
  }

  /// Camera parameters, sanitised where the projection could not use them (validate_model()
  /// already warned about each).
  void add_camera(Scene& scene, const tinygltf::Node& node, NodeId id) {
    const tinygltf::Camera& cam = m_.cameras[static_cast<std::size_t>(node.camera)];
    CameraDesc d;
    d.name = !cam.name.empty() ? cam.name : node.name;
    d.node = id;
    const auto good = [](double v) { return std::isfinite(v) && std::isfinite(static_cast<float>(v)); };
    if (cam.type == "orthographic") {
      const auto& o = cam.orthographic;
      d.kind = CameraDesc::Kind::orthographic;
      d.xmag = good(o.xmag) && o.xmag != 0.0 ? static_cast<float>(std::abs(o.xmag)) : 1.0f;
      d.ymag = good(o.ymag) && o.ymag != 0.0 ? static_cast<float>(std::abs(o.ymag)) : 1.0f;
      d.znear = good(o.znear) && o.znear >= 0.0 ? static_cast<float>(o.znear) : 0.0f;
      d.zfar = good(o.zfar) && o.zfar > d.znear ? static_cast<float>(o.zfar) : d.znear + 1000.0f;
    } else {
      const auto& p = cam.perspective;
      d.kind = CameraDesc::Kind::perspective;
      if (good(p.yfov) && p.yfov > 0.0 && p.yfov < 3.14159) d.yfov = static_cast<float>(p.yfov);
      if (good(p.znear) && p.znear > 0.0) d.znear = static_cast<float>(p.znear);
      if (p.zfar != 0.0 && good(p.zfar) && p.zfar > d.znear) d.zfar = static_cast<float>(p.zfar);
      if (good(p.aspectRatio) && p.aspectRatio > 0.0) d.aspect = static_cast<float>(p.aspectRatio);
    }
    scene.cameras.push_back(std::move(d));
  }

  void count_node(const std::string& path) {
    if (++nodes_ > ctx_.options.max_nodes) {
      ctx_.fail(path, "more than max_nodes = " + std::to_string(ctx_.options.max_nodes) + " nodes");
    }
  }

  /// EXT_mesh_gpu_instancing: one child node per instance, carrying the mesh. The spec applies
  /// the instance transform before the node's, which is exactly a child's local transform.
  bool add_instances(Scene& scene, const tinygltf::Node& node, int g, NodeId parent,
                     const std::string& path) {
    const auto ext = node.extensions.find(kInstancing);
    if (ext == node.extensions.end() || node.mesh < 0) return false;
    const std::string epath = path + ".extensions." + kInstancing;
    const tinygltf::Value& attrs = ext->second.Get("attributes");
    if (!ext->second.IsObject() || !attrs.IsObject()) ctx_.fail(epath + ".attributes", "expected an object");
    std::vector<float> columns[3];
    const char* names[3] = {"TRANSLATION", "ROTATION", "SCALE"};
    const std::uint32_t comps[3] = {3, 4, 3};
    std::size_t count = 0;
    bool any = false;
    // The declared instance count, charged before any accessor is read or node added.
    for (int k = 0; k < 3; ++k) {
      const tinygltf::Value& v = attrs.Get(names[k]);
      if (!attrs.Has(names[k]) || !v.IsInt() || v.Get<int>() < 0 ||
          static_cast<std::size_t>(v.Get<int>()) >= m_.accessors.size()) {
        continue;
      }
      const std::uint64_t declared = m_.accessors[static_cast<std::size_t>(v.Get<int>())].count;
      if (declared > ctx_.options.max_nodes)
        ctx_.fail(epath + ".attributes." + names[k], "more instances than max_nodes");
      charge_nodes(scene, declared, node.mesh, epath);
      break;
    }
    for (int k = 0; k < 3; ++k) {
      if (!attrs.Has(names[k])) continue;
      const std::string apath = epath + ".attributes." + names[k];
      const tinygltf::Value& v = attrs.Get(names[k]);
      if (!v.IsInt() || v.Get<int>() < 0 || static_cast<std::size_t>(v.Get<int>()) >= m_.accessors.size()) {
        ctx_.fail(apath, "expected the index of an existing accessor");
      }
      const tinygltf::Accessor& a = m_.accessors[static_cast<std::size_t>(v.Get<int>())];
      if (any && a.count != count) ctx_.fail(apath, "instance attributes have different counts");
      count = a.count;
      any = true;
      if (count > ctx_.options.max_nodes) ctx_.fail(apath, "more instances than max_nodes");
      charge(a.count * comps[k], apath);
      columns[k] = reader_.read_floats(v.Get<int>(), comps[k], apath);
    }
    if (!any) {
      ctx_.warn(epath, "no instance attributes; extension ignored");
      return false;
    }
    for (std::size_t i = 0; i < count; ++i) {
      count_node(epath);
      glm::vec3 t(0.0f);
      glm::vec3 s(1.0f);
      glm::quat r(1.0f, 0.0f, 0.0f, 0.0f);
      if (!columns[0].empty()) t = glm::vec3(columns[0][3 * i], columns[0][3 * i + 1], columns[0][3 * i + 2]);
      if (!columns[2].empty()) s = glm::vec3(columns[2][3 * i], columns[2][3 * i + 1], columns[2][3 * i + 2]);
      if (!finite(t) || !finite(s))
        ctx_.fail(epath, "instance " + std::to_string(i) + " transform is not finite");
      if (!columns[1].empty()) {
        const float* q = &columns[1][4 * i];
        r = sanitized_rotation(q[0], q[1], q[2], q[3], epath + ".attributes.ROTATION", ctx_);
      }
      record_origin(scene.graph.add_node(parent, {}, LocalTransform::from_trs(t, r, s), node.mesh), g,
                    static_cast<std::int64_t>(i));
    }
    return true;
  }

  void build_nodes(Scene& scene) {
    node_ids_.assign(m_.nodes.size(), invalid_node);
    int chosen = ctx_.options.scene;
    if (chosen >= 0) {
      if (static_cast<std::size_t>(chosen) >= m_.scenes.size()) {
        ctx_.fail("scenes", "requested scene " + std::to_string(chosen) + " does not exist (there are " +
                                std::to_string(m_.scenes.size()) + ")");
      }
    } else if (m_.defaultScene >= 0) {
      chosen = m_.defaultScene;
    } else if (!m_.scenes.empty()) {
      chosen = 0;
    } else {
      if (!m_.nodes.empty()) ctx_.warn("", "no scenes: nodes are not instanced");
      return;
    }
    const tinygltf::Scene& s = m_.scenes[static_cast<std::size_t>(chosen)];
    std::deque<std::pair<int, NodeId>> queue;
    for (const int root : s.nodes) queue.emplace_back(root, invalid_node);
    // Validation proved the hierarchy a forest, so breadth-first order visits each node once and
    // every parent is added before its children.
    while (!queue.empty()) {
      const auto [g, parent] = queue.front();
      queue.pop_front();
      const tinygltf::Node& node = m_.nodes[static_cast<std::size_t>(g)];
      const std::string path = json_path("nodes", static_cast<std::size_t>(g));
      count_node(path);
      const LocalTransform local = node_transform(node, path);
      const bool instanced = node.extensions.count(kInstancing) != 0 && node.mesh >= 0;
      const bool portal = is_portal_node(node);
      const std::int32_t mesh = (instanced || portal) ? no_mesh : node.mesh;
      charge_nodes(scene, 1, mesh, path);
      const NodeId id = scene.graph.add_node(parent, node.name, local, mesh);
      record_origin(id, g, -1);
      node_ids_[static_cast<std::size_t>(g)] = id;
      const auto cam = static_cast<std::size_t>(node.camera);
      if (node.camera >= 0 && !(cam < doc_.unknown_cameras.size() && doc_.unknown_cameras[cam])) {
        add_camera(scene, node, id);
      }
      if (instanced && !portal) add_instances(scene, node, g, id, path);
      for (const int child : node.children) queue.emplace_back(child, id);
    }
  }

  const tinygltf::Model& m_;
  const PreparedDocument& doc_;
  LoadContext& ctx_;
  AccessorReader reader_;
  std::vector<NodeId> node_ids_;
  std::vector<std::pair<int, std::int64_t>> origin_;  // per graph node: glTF node, instance or -1
  std::uint64_t read_values_{0};
  std::uint64_t triangles_{0};
  std::uint64_t nodes_{0};
  std::size_t skipped_primitives_{0};
};

Scene load_bytes(std::span<const unsigned char> bytes, const std::filesystem::path& base_dir,
                 LoadContext& ctx) {
  PreparedDocument doc;
  if (is_glb(bytes)) {
    const GlbChunks glb = parse_glb(bytes, ctx);
    doc = prepare_document(glb.json, true, &glb, ctx);
  } else {
    doc = prepare_document(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), false,
                           nullptr, ctx);
  }
  tinygltf::Model model = parse_with_tinygltf(doc, base_dir, ctx);
  decode_meshopt(model, doc, ctx);
  decode_draco(model, doc, ctx);
  validate_model(model, doc, ctx);
  return SceneBuilder(model, doc, ctx).build();
}

}  // namespace
}  // namespace gltf_detail

Scene load_gltf(const std::filesystem::path& file, const GltfLoadOptions& options) {
  gltf_detail::LoadContext ctx{file.string(), options, {}, file.parent_path(), {}, false};
  std::error_code ec;
  if (const std::uintmax_t size = std::filesystem::file_size(file, ec); !ec) {
    ctx.add_input(size);
    ctx.charge(size, "", "reading the file");
    // A .gltf is all JSON: charge its parse before reading a byte (a 1 GiB data: URI is refused
    // here, without touching memory); a GLB's JSON chunk is charged once it is found.
    char magic[4] = {};
    std::ifstream(file, std::ios::binary).read(magic, sizeof magic);
    if (std::memcmp(magic, "glTF", 4) != 0) {
      ctx.charge(gltf_detail::kJsonParseBytesPerByte * size, "", "parsing the JSON");
      ctx.json_parse_charged = true;
    }
  }
  const std::vector<unsigned char> bytes = gltf_detail::read_file_bounded(file, options.max_file_bytes, ctx);
  return gltf_detail::load_bytes(bytes, file.parent_path(), ctx);
}

Scene load_gltf_from_memory(const void* data, std::size_t size, const std::filesystem::path& base_dir,
                            const std::string& name, const GltfLoadOptions& options) {
  gltf_detail::LoadContext ctx{name, options, {}, base_dir, {}, false};
  ctx.add_input(size);  // the caller holds the bytes: nothing to charge for them
  if (size > options.max_file_bytes) {
    ctx.fail("", std::to_string(size) + " bytes, more than the limit of " +
                     std::to_string(options.max_file_bytes));
  }
  if (data == nullptr && size > 0) ctx.fail("", "null data");
  const std::span<const unsigned char> bytes(static_cast<const unsigned char*>(data), size);
  return gltf_detail::load_bytes(bytes, base_dir, ctx);
}

}  // namespace cullkit
