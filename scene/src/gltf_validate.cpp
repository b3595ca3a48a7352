// Validation of a parsed glTF model beyond tinygltf (which accepts unresolved indices, node
// cycles, nodes with two parents and out-of-range byte ranges). Every failure names the JSON
// path; byte arithmetic is 64-bit on values the schema check bounded (indices < 2^31, byte
// counts < 2^53, strides <= 252), so no sum or product here can overflow.
#include "gltf_internal.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string_view>

namespace cullkit::gltf_detail {

namespace {

constexpr int kTargetElementArrayBuffer = 34963;

class ModelValidator {
 public:
  ModelValidator(const tinygltf::Model& model, const PreparedDocument& doc, LoadContext& ctx)
      : m_(model), doc_(doc), ctx_(ctx) {}

  void run() {
    check_extensions();
    check_buffer_views();
    check_accessors();
    check_meshes();
    check_materials_and_textures();
    check_skins_animations_cameras();
    check_nodes();
    check_scenes();
    check_skinned_joints();
    check_accessor_data();
    check_cameras();
  }

 private:
  template <typename T>
  void check_ref(int index, const std::vector<T>& array, std::string_view what, const std::string& path,
                 bool optional = true) const {
    if (index < 0 && optional) return;
    if (index < 0 || static_cast<std::size_t>(index) >= array.size()) {
      ctx_.fail(path, std::string(what) + " " + std::to_string(index) + " does not exist (there are " +
                          std::to_string(array.size()) + ")");
    }
  }

  void check_extensions() const {
    static constexpr std::string_view kGeometryChanging[] = {"KHR_meshopt_compression"};
    static constexpr std::string_view kSupported[] = {"KHR_mesh_quantization", "EXT_mesh_gpu_instancing",
                                                      "EXT_meshopt_compression",
                                                      "KHR_draco_mesh_compression"};
    const auto listed = [](const std::vector<std::string>& list, std::string_view name) {
      return std::find(list.begin(), list.end(), name) != list.end();
    };
    if (listed(m_.extensionsUsed, "KHR_mesh_quantization") &&
        !listed(m_.extensionsRequired, "KHR_mesh_quantization")) {
      ctx_.warn("extensionsRequired", "KHR_mesh_quantization is used but not required");
    }
    for (std::size_t i = 0; i < m_.extensionsRequired.size(); ++i) {
      const std::string& e = m_.extensionsRequired[i];
      if (std::find(std::begin(kGeometryChanging), std::end(kGeometryChanging), e) !=
          std::end(kGeometryChanging)) {
        ctx_.fail(json_path("extensionsRequired", i),
                  "required extension " + e + " compresses geometry and is not supported");
      }
      if (std::find(std::begin(kSupported), std::end(kSupported), e) == std::end(kSupported)) {
        ctx_.warn(json_path("extensionsRequired", i),
                  "required extension " + e + " is not supported; it does not change geometry, ignored");
      }
    }
  }

  void check_buffer_views() const {
    for (std::size_t i = 0; i < m_.bufferViews.size(); ++i) {
      const tinygltf::BufferView& v = m_.bufferViews[i];
      const std::string p = json_path("bufferViews", i);
      check_ref(v.buffer, m_.buffers, "buffer", p + ".buffer", false);
      if (v.byteLength == 0) ctx_.fail(p + ".byteLength", "must be at least 1");
      const std::uint64_t length = buffer_length(m_, doc_, static_cast<std::size_t>(v.buffer));
      if (v.byteOffset > length || v.byteLength > length - v.byteOffset) {
        ctx_.fail(p, "range [" + std::to_string(v.byteOffset) + ", " +
                         std::to_string(v.byteOffset + v.byteLength) + ") exceeds buffer " +
                         std::to_string(v.buffer) + " of " + std::to_string(length) + " bytes");
      }
      if (v.byteStride != 0 && (v.byteStride < 4 || v.byteStride > 252 || v.byteStride % 4 != 0)) {
        ctx_.fail(p + ".byteStride",
                  "must be a multiple of 4 in [4, 252], got " + std::to_string(v.byteStride));
      }
      if (v.byteStride != 0 && static_cast<std::size_t>(v.byteStride) > v.byteLength) {
        ctx_.fail(p + ".byteStride", "larger than byteLength " + std::to_string(v.byteLength));
      }
      if (v.target == kTargetElementArrayBuffer && v.byteStride != 0) {
        ctx_.fail(p + ".byteStride", "an index buffer view must not define byteStride");
      }
    }
  }

  /// Checks that `count` elements of `esize` bytes at `offset` with `stride` fit in `view`.
  void check_range(int view, std::uint64_t offset, std::uint64_t count, std::uint64_t esize,
                   std::uint64_t stride, const std::string& path) const {
    const std::uint64_t length = m_.bufferViews[static_cast<std::size_t>(view)].byteLength;
    const std::uint64_t end = offset + stride * (count - 1) + esize;
    if (offset > length || end > length) {
      ctx_.fail(path, "needs bytes [" + std::to_string(offset) + ", " + std::to_string(end) +
                          ") of bufferView " + std::to_string(view) + ", which has " +
                          std::to_string(length));
    }
  }

  void check_accessors() const {
    for (std::size_t i = 0; i < m_.accessors.size(); ++i) {
      const tinygltf::Accessor& a = m_.accessors[i];
      const std::string p = json_path("accessors", i);
      if (doc_.unreadable(static_cast<int>(i)) != nullptr) continue;  // the schema check warned
      const std::uint32_t csize = component_size(a.componentType);
      if (csize == 0)
        ctx_.fail(p + ".componentType", "invalid component type " + std::to_string(a.componentType));
      const std::uint32_t esize = element_size(a.componentType, a.type);
      if (esize == 0) ctx_.fail(p + ".type", "invalid accessor type");
      if (a.count == 0) ctx_.fail(p + ".count", "must be at least 1");
      if (a.normalized && (a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT ||
                           a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)) {
        ctx_.warn(p + ".normalized", "only allowed for 8- and 16-bit integers; ignored");
      }
      if (a.bufferView >= 0) {
        check_ref(a.bufferView, m_.bufferViews, "bufferView", p + ".bufferView");
        const tinygltf::BufferView& v = m_.bufferViews[static_cast<std::size_t>(a.bufferView)];
        if (a.byteOffset % csize != 0 || (v.byteOffset + a.byteOffset) % csize != 0) {
          ctx_.fail(p + ".byteOffset", "not aligned to the component size " + std::to_string(csize));
        }
        if (v.byteStride != 0 && static_cast<std::uint32_t>(v.byteStride) < esize) {
          ctx_.fail(p, "bufferView byteStride " + std::to_string(v.byteStride) +
                           " is smaller than the element size " + std::to_string(esize));
        }
        const std::uint64_t stride = v.byteStride != 0 ? static_cast<std::uint64_t>(v.byteStride) : esize;
        check_range(a.bufferView, a.byteOffset, a.count, esize, stride, p);
      } else if (a.byteOffset != 0) {
        ctx_.warn(p + ".byteOffset", "given without a bufferView; ignored");
      }
      if (a.sparse.isSparse) check_sparse(a, p + ".sparse", esize);
    }
  }

  void check_sparse(const tinygltf::Accessor& a, const std::string& p, std::uint32_t esize) const {
    const auto count = static_cast<std::uint64_t>(a.sparse.count);
    if (a.sparse.count < 1 || count > a.count) {
      ctx_.fail(p + ".count", "must be in [1, " + std::to_string(a.count) + "]");
    }
    const int itype = a.sparse.indices.componentType;
    if (itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
      ctx_.fail(p + ".indices.componentType", "must be an unsigned integer type");
    }
    const std::pair<int, std::string> views[] = {{a.sparse.indices.bufferView, p + ".indices.bufferView"},
                                                 {a.sparse.values.bufferView, p + ".values.bufferView"}};
    for (const auto& [view, path] : views) {
      check_ref(view, m_.bufferViews, "bufferView", path, false);
      if (m_.bufferViews[static_cast<std::size_t>(view)].byteStride != 0) {
        ctx_.fail(path, "a sparse bufferView must not define byteStride");
      }
    }
    const std::uint32_t isize = component_size(itype);
    check_range(a.sparse.indices.bufferView, static_cast<std::uint64_t>(a.sparse.indices.byteOffset), count,
                isize, isize, p + ".indices");
    check_range(a.sparse.values.bufferView, static_cast<std::uint64_t>(a.sparse.values.byteOffset), count,
                esize, esize, p + ".values");
  }

  /// A referenced accessor exists and has a known format.
  void check_readable(int accessor, const std::string& path) const {
    check_ref(accessor, m_.accessors, "accessor", path, false);
    if (const std::string* why = doc_.unreadable(accessor)) {
      ctx_.fail(path, "accessor " + std::to_string(accessor) + " cannot be used: " + *why);
    }
  }

  void check_attribute(int accessor, const std::string& path) const {
    check_readable(accessor, path);
    const tinygltf::Accessor& a = m_.accessors[static_cast<std::size_t>(accessor)];
    if (a.bufferView >= 0 && a.byteOffset % 4 != 0) {
      ctx_.fail(path, "vertex attribute accessor byteOffset " + std::to_string(a.byteOffset) +
                          " is not a multiple of 4");
    }
  }

  void check_meshes() const {
    for (std::size_t mi = 0; mi < m_.meshes.size(); ++mi) {
      const tinygltf::Mesh& mesh = m_.meshes[mi];
      if (mesh.primitives.empty()) ctx_.fail(json_path("meshes", mi) + ".primitives", "must not be empty");
      for (std::size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
        const tinygltf::Primitive& prim = mesh.primitives[pi];
        const std::string p = json_path("meshes", mi) + "." + json_path("primitives", pi);
        // An unknown mode was warned about by the schema check; the loader skips the primitive.
        for (const auto& [name, accessor] : prim.attributes)
          check_attribute(accessor, p + ".attributes." + name);
        for (std::size_t t = 0; t < prim.targets.size(); ++t) {
          for (const auto& [name, accessor] : prim.targets[t]) {
            check_readable(accessor, p + "." + json_path("targets", t) + "." + name);
          }
        }
        check_equal_counts(prim, p);
        check_ref(prim.material, m_.materials, "material", p + ".material");
        if (const auto pos = prim.attributes.find("POSITION"); pos != prim.attributes.end()) {
          const tinygltf::Accessor& a = m_.accessors[static_cast<std::size_t>(pos->second)];
          const bool quantized = a.componentType == TINYGLTF_COMPONENT_TYPE_BYTE ||
                                 a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                                 a.componentType == TINYGLTF_COMPONENT_TYPE_SHORT ||
                                 a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
          if (a.type != TINYGLTF_TYPE_VEC3 ||
              (a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT && !quantized)) {
            ctx_.fail(p + ".attributes.POSITION",
                      "must be VEC3 of FLOAT (or of 8/16-bit integers with KHR_mesh_quantization)");
          }
        }
        int indices = prim.indices;
        if (const auto it = doc_.detached_indices.find({static_cast<int>(mi), static_cast<int>(pi)});
            it != doc_.detached_indices.end()) {
          indices = it->second;
        }
        if (indices >= 0) {
          check_readable(indices, p + ".indices");
          const tinygltf::Accessor& a = m_.accessors[static_cast<std::size_t>(indices)];
          if (a.type != TINYGLTF_TYPE_SCALAR || (a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                                                 a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                                                 a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)) {
            ctx_.fail(p + ".indices", "must be SCALAR of UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
          }
          if (a.bufferView >= 0 && m_.bufferViews[static_cast<std::size_t>(a.bufferView)].byteStride != 0) {
            ctx_.fail(p + ".indices",
                      "index data must be tightly packed (its bufferView defines byteStride)");
          }
        }
      }
    }
  }

  /// Every attribute of a primitive and of each of its morph targets has the same count
  /// (glTF 2.0, 3.7.2.1: "All attribute accessors for a given primitive MUST have the same count").
  void check_equal_counts(const tinygltf::Primitive& prim, const std::string& p) const {
    const std::string* first_name = nullptr;
    std::size_t count = 0;
    const auto check = [&](const std::string& name, int accessor, const std::string& path) {
      const std::size_t c = m_.accessors[static_cast<std::size_t>(accessor)].count;
      if (first_name == nullptr) {
        first_name = &name;
        count = c;
      } else if (c != count) {
        ctx_.fail(path, "accessor count " + std::to_string(c) + " differs from the " + std::to_string(count) +
                            " of attribute " + *first_name +
                            " (all attributes of a primitive and its morph "
                            "targets must have the same count)");
      }
    };
    for (const auto& [name, accessor] : prim.attributes) check(name, accessor, p + ".attributes." + name);
    for (std::size_t t = 0; t < prim.targets.size(); ++t) {
      for (const auto& [name, accessor] : prim.targets[t]) {
        check(name, accessor, p + "." + json_path("targets", t) + "." + name);
      }
    }
  }

  void check_texture_ref(const int index, const std::string& path) const {
    check_ref(index, m_.textures, "texture", path);
  }

  void check_materials_and_textures() const {
    for (std::size_t i = 0; i < m_.materials.size(); ++i) {
      const tinygltf::Material& mat = m_.materials[i];
      const std::string p = json_path("materials", i);
      check_texture_ref(mat.pbrMetallicRoughness.baseColorTexture.index,
                        p + ".pbrMetallicRoughness.baseColorTexture.index");
      check_texture_ref(mat.pbrMetallicRoughness.metallicRoughnessTexture.index,
                        p + ".pbrMetallicRoughness.metallicRoughnessTexture.index");
      check_texture_ref(mat.normalTexture.index, p + ".normalTexture.index");
      check_texture_ref(mat.occlusionTexture.index, p + ".occlusionTexture.index");
      check_texture_ref(mat.emissiveTexture.index, p + ".emissiveTexture.index");
    }
    for (std::size_t i = 0; i < m_.textures.size(); ++i) {
      check_ref(m_.textures[i].source, m_.images, "image", json_path("textures", i) + ".source");
      check_ref(m_.textures[i].sampler, m_.samplers, "sampler", json_path("textures", i) + ".sampler");
    }
    for (std::size_t i = 0; i < m_.images.size(); ++i) {
      check_ref(m_.images[i].bufferView, m_.bufferViews, "bufferView",
                json_path("images", i) + ".bufferView");
    }
  }

  void check_skins_animations_cameras() const {
    for (std::size_t i = 0; i < m_.skins.size(); ++i) {
      const tinygltf::Skin& s = m_.skins[i];
      const std::string p = json_path("skins", i);
      check_ref(s.inverseBindMatrices, m_.accessors, "accessor", p + ".inverseBindMatrices");
      check_ref(s.skeleton, m_.nodes, "node", p + ".skeleton");
      for (std::size_t j = 0; j < s.joints.size(); ++j) {
        check_ref(s.joints[j], m_.nodes, "node", p + "." + json_path("joints", j), false);
      }
    }
    for (std::size_t i = 0; i < m_.animations.size(); ++i) {
      const tinygltf::Animation& an = m_.animations[i];
      const std::string p = json_path("animations", i);
      for (std::size_t c = 0; c < an.channels.size(); ++c) {
        const std::string cp = p + "." + json_path("channels", c);
        check_ref(an.channels[c].sampler, an.samplers, "sampler", cp + ".sampler", false);
        check_ref(an.channels[c].target_node, m_.nodes, "node", cp + ".target.node");
      }
      for (std::size_t s = 0; s < an.samplers.size(); ++s) {
        const std::string sp = p + "." + json_path("samplers", s);
        check_ref(an.samplers[s].input, m_.accessors, "accessor", sp + ".input", false);
        check_ref(an.samplers[s].output, m_.accessors, "accessor", sp + ".output", false);
      }
    }
  }

  /// References, then the forest: every node has at most one parent and following parents
  /// from any node reaches a root (no cycles).
  void check_nodes() {
    const std::size_t n = m_.nodes.size();
    parent_.assign(n, -1);
    for (std::size_t i = 0; i < n; ++i) {
      const tinygltf::Node& node = m_.nodes[i];
      const std::string p = json_path("nodes", i);
      check_ref(node.mesh, m_.meshes, "mesh", p + ".mesh");
      check_ref(node.camera, m_.cameras, "camera", p + ".camera");
      check_ref(node.skin, m_.skins, "skin", p + ".skin");
      for (std::size_t c = 0; c < node.children.size(); ++c) {
        const int child = node.children[c];
        const std::string cp = p + "." + json_path("children", c);
        check_ref(child, m_.nodes, "node", cp, false);
        if (static_cast<std::size_t>(child) == i) ctx_.fail(cp, "node is its own child (cycle)");
        if (parent_[static_cast<std::size_t>(child)] >= 0) {
          ctx_.fail(cp, "node " + std::to_string(child) + " already has parent " +
                            std::to_string(parent_[static_cast<std::size_t>(child)]) +
                            " (a node may have one parent)");
        }
        parent_[static_cast<std::size_t>(child)] = static_cast<int>(i);
      }
    }
    // With one parent each, a node lies on or under a cycle exactly when walking up never ends
    // at a root. Colour walks: 0 unknown, 1 on the current walk, 2 reaches a root.
    std::vector<std::uint8_t> state(n, 0);
    std::vector<std::size_t> walk;
    for (std::size_t start = 0; start < n; ++start) {
      walk.clear();
      std::size_t v = start;
      while (state[v] == 0) {
        state[v] = 1;
        walk.push_back(v);
        if (parent_[v] < 0) break;
        v = static_cast<std::size_t>(parent_[v]);
      }
      if (state[v] == 1 && parent_[v] >= 0) {
        ctx_.fail(json_path("nodes", v) + ".children",
                  "node hierarchy has a cycle through node " + std::to_string(v));
      }
      for (const std::size_t w : walk) state[w] = 2;
    }
  }

  void check_scenes() const {
    if (m_.defaultScene >= 0) check_ref(m_.defaultScene, m_.scenes, "scene", "scene");
    for (std::size_t s = 0; s < m_.scenes.size(); ++s) {
      const std::string p = json_path("scenes", s);
      std::vector<int> seen;
      for (std::size_t k = 0; k < m_.scenes[s].nodes.size(); ++k) {
        const int node = m_.scenes[s].nodes[k];
        const std::string np = p + "." + json_path("nodes", k);
        check_ref(node, m_.nodes, "node", np, false);
        if (parent_[static_cast<std::size_t>(node)] >= 0) {
          ctx_.fail(np, "node " + std::to_string(node) + " is a child of node " +
                            std::to_string(parent_[static_cast<std::size_t>(node)]) + ", not a root");
        }
        seen.push_back(node);
      }
      std::sort(seen.begin(), seen.end());
      if (std::adjacent_find(seen.begin(), seen.end()) != seen.end())
        ctx_.fail(p + ".nodes", "lists a node twice");
    }
  }

  /// JOINTS_n values of skinned meshes must index the skin's joints.
  void check_skinned_joints() const {
    const AccessorReader reader(m_, doc_, ctx_);
    for (std::size_t i = 0; i < m_.nodes.size(); ++i) {
      const tinygltf::Node& node = m_.nodes[i];
      if (node.mesh < 0 || node.skin < 0) continue;
      const std::size_t joints = m_.skins[static_cast<std::size_t>(node.skin)].joints.size();
      const tinygltf::Mesh& mesh = m_.meshes[static_cast<std::size_t>(node.mesh)];
      for (std::size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
        for (const auto& [name, accessor] : mesh.primitives[pi].attributes) {
          if (name.rfind("JOINTS_", 0) != 0) continue;
          const std::string p = json_path("meshes", static_cast<std::size_t>(node.mesh)) + "." +
                                json_path("primitives", pi) + ".attributes." + name;
          for (const std::uint32_t j : reader.read_integer_components(accessor, p)) {
            if (j >= joints) {
              ctx_.fail(p, "joint index " + std::to_string(j) + " >= the " + std::to_string(joints) +
                               " joints of " + json_path("skins", static_cast<std::size_t>(node.skin)) +
                               " (used by " + json_path("nodes", i) + ")");
            }
          }
        }
      }
    }
  }

  /// Declared min/max against the data and non-finite float elements: warnings (bounds always
  /// come from the data; non-finite positions are refused when the mesh is built).
  void check_accessor_data() const {
    const AccessorReader reader(m_, doc_, ctx_);
    for (std::size_t i = 0; i < m_.accessors.size(); ++i) {
      const tinygltf::Accessor& a = m_.accessors[i];
      if (doc_.unreadable(static_cast<int>(i)) != nullptr) continue;
      const bool has_bounds = !a.minValues.empty() || !a.maxValues.empty();
      if (!has_bounds && a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT) continue;
      if (a.bufferView >= 0) {
        const auto b =
            static_cast<std::size_t>(m_.bufferViews[static_cast<std::size_t>(a.bufferView)].buffer);
        if (b < doc_.buffer_missing.size() && doc_.buffer_missing[b]) continue;
      }
      const std::uint64_t values = a.count * component_count(a.type);
      if (values > (1u << 26) || values > ctx_.options.max_triangles * 12ull ||
          !ctx_.affordable(values * sizeof(double))) {
        continue;  // only checked where read (the read then charges the memory budget)
      }
      const std::string p = json_path("accessors", i);
      const std::vector<double> raw = reader.read_raw(static_cast<int>(i), p);
      const std::size_t comps = component_count(a.type);
      std::vector<double> lo(comps, std::numeric_limits<double>::infinity());
      std::vector<double> hi(comps, -std::numeric_limits<double>::infinity());
      bool finite = true;
      for (std::size_t k = 0; k < raw.size(); ++k) {
        finite = finite && std::isfinite(raw[k]);
        lo[k % comps] = std::min(lo[k % comps], raw[k]);
        hi[k % comps] = std::max(hi[k % comps], raw[k]);
      }
      if (!finite) ctx_.warn(p, "contains NaN or infinite elements");
      if (has_bounds && (a.minValues.size() != comps || a.maxValues.size() != comps)) {
        ctx_.warn(p, "min/max have the wrong number of components; ignored");
        continue;
      }
      for (std::size_t c = 0; c < comps && has_bounds && finite; ++c) {
        const bool is_float = a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT;
        const double declared_lo = is_float ? static_cast<float>(a.minValues[c]) : a.minValues[c];
        const double declared_hi = is_float ? static_cast<float>(a.maxValues[c]) : a.maxValues[c];
        if (declared_lo != lo[c] || declared_hi != hi[c]) {
          ctx_.warn(p, "min/max do not match the data; ignored (bounds come from the data)");
          break;
        }
      }
    }
  }

  /// Camera parameters the projection cannot use; the loader replaces them (see docs/gltf.md).
  void check_cameras() const {
    const auto bad = [](double v) { return !std::isfinite(v) || !std::isfinite(static_cast<float>(v)); };
    for (std::size_t i = 0; i < m_.cameras.size(); ++i) {
      const tinygltf::Camera& c = m_.cameras[i];
      const std::string p = json_path("cameras", i);
      if (i < doc_.unknown_cameras.size() && doc_.unknown_cameras[i]) continue;  // skipped by the loader
      if (c.type == "orthographic") {
        const auto& o = c.orthographic;
        if (bad(o.xmag) || bad(o.ymag) || o.xmag == 0.0 || o.ymag == 0.0) {
          ctx_.warn(p + ".orthographic", "xmag/ymag must be finite and non-zero; 1 used");
        }
        if (bad(o.znear) || bad(o.zfar) || o.znear < 0.0 || o.zfar <= o.znear) {
          ctx_.warn(p + ".orthographic", "need 0 <= znear < zfar, finite; sanitised");
        }
      } else {
        const auto& q = c.perspective;
        if (bad(q.yfov) || q.yfov <= 0.0 || q.yfov >= 3.14159)
          ctx_.warn(p + ".perspective.yfov", "must be in (0, pi); 0.8 used");
        if (bad(q.znear) || q.znear <= 0.0)
          ctx_.warn(p + ".perspective.znear", "must be finite and > 0; 0.1 used");
        if (q.zfar != 0.0 && (bad(q.zfar) || q.zfar <= q.znear)) {
          ctx_.warn(p + ".perspective.zfar", "must be finite and > znear; infinite far plane used");
        }
        if (q.aspectRatio != 0.0 && (bad(q.aspectRatio) || q.aspectRatio < 0.0)) {
          ctx_.warn(p + ".perspective.aspectRatio", "must be > 0; viewport aspect used");
        }
      }
    }
  }

  const tinygltf::Model& m_;
  const PreparedDocument& doc_;
  LoadContext& ctx_;
  std::vector<int> parent_;
};

}  // namespace

void validate_model(const tinygltf::Model& model, const PreparedDocument& doc, LoadContext& ctx) {
  ModelValidator(model, doc, ctx).run();
}

}  // namespace cullkit::gltf_detail
