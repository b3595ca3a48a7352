// Strict JSON checks of the glTF 2.0 schema for the properties cullkit reads or that tinygltf
// would misread silently (a collection that is an object, a string where a number belongs,
// missing required properties), and the rewrites that let tinygltf accept valid files it refuses.
#include "gltf_internal.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <limits>

namespace cullkit::gltf_detail {

namespace {

using nlohmann::json;

/// Largest glTF index tinygltf can hold (it stores indices as int).
constexpr std::uint64_t kMaxIndex = static_cast<std::uint64_t>(std::numeric_limits<int>::max());
/// Largest byte count or offset: exact in a double, far above any file limit.
constexpr std::uint64_t kMaxByteValue = 1ull << 53;

/// Refuses nesting beyond kMaxJsonDepth with one linear scan (strings skipped), before parsing.
void check_depth(std::string_view text, const LoadContext& ctx) {
  int depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth) {
        ctx.fail("", "JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
      }
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

class SchemaChecker {
 public:
  explicit SchemaChecker(LoadContext& ctx) : ctx_(ctx) {}

  void check_root(const json& root) {
    if (!root.is_object()) ctx_.fail("", "the JSON root is not an object");
    check_asset(root);
    check_uint(root, "scene", "", false);
    check_string_array(root, "extensionsUsed", "");
    check_string_array(root, "extensionsRequired", "");
    for_each_object(root, "scenes", "",
                    [&](const json& o, const std::string& p) { check_uint_array(o, "nodes", p, false); });
    for_each_object(root, "nodes", "", [&](const json& o, const std::string& p) { check_node(o, p); });
    for_each_object(root, "meshes", "", [&](const json& o, const std::string& p) { check_mesh(o, p); });
    for_each_object(root, "accessors", "",
                    [&](const json& o, const std::string& p) { check_accessor(o, p); });
    for_each_object(root, "bufferViews", "", [&](const json& o, const std::string& p) {
      check_uint(o, "buffer", p, true);
      check_bytes(o, "byteOffset", p, false);
      check_bytes(o, "byteLength", p, true);
      check_uint(o, "byteStride", p, false);
      check_uint(o, "target", p, false);
    });
    for_each_object(root, "buffers", "", [&](const json& o, const std::string& p) {
      check_string(o, "uri", p, false);
      check_bytes(o, "byteLength", p, true);
      if (o["byteLength"] == 0) ctx_.warn(p + ".byteLength", "zero-length buffer");
    });
    for_each_object(root, "materials", "",
                    [&](const json& o, const std::string& p) { check_material(o, p); });
    for_each_object(root, "textures", "", [&](const json& o, const std::string& p) {
      check_uint(o, "sampler", p, false);
      check_uint(o, "source", p, false);
    });
    for_each_object(root, "images", "", [&](const json& o, const std::string& p) {
      check_string(o, "uri", p, false);
      check_string(o, "mimeType", p, false);
      check_uint(o, "bufferView", p, false);
    });
    for_each_object(root, "samplers", "", [&](const json& o, const std::string& p) {
      for (const char* key : {"magFilter", "minFilter", "wrapS", "wrapT"}) check_uint(o, key, p, false);
    });
    for_each_object(root, "cameras", "", [&](const json& o, const std::string& p) { check_camera(o, p); });
    for_each_object(root, "skins", "", [&](const json& o, const std::string& p) {
      check_uint(o, "inverseBindMatrices", p, false);
      check_uint(o, "skeleton", p, false);
      check_uint_array(o, "joints", p, true);
    });
    for_each_object(root, "animations", "",
                    [&](const json& o, const std::string& p) { check_animation(o, p); });
    check_declared_extensions(root);
  }

 private:
  static std::string member(const std::string& path, std::string_view key) {
    return path.empty() ? std::string(key) : path + "." + std::string(key);
  }
  const json* find(const json& o, const char* key, const std::string& path, bool required) const {
    const auto it = o.find(key);
    if (it == o.end()) {
      if (required) ctx_.fail(member(path, key), "required property is missing");
      return nullptr;
    }
    return &*it;
  }
  static bool is_uint(const json& v, std::uint64_t max) {
    if (v.is_number_unsigned()) return v.get<std::uint64_t>() <= max;
    if (v.is_number_integer())
      return v.get<std::int64_t>() >= 0 && static_cast<std::uint64_t>(v.get<std::int64_t>()) <= max;
    return false;
  }
  void check_uint(const json& o, const char* key, const std::string& path, bool required) const {
    if (const json* v = find(o, key, path, required); v != nullptr && !is_uint(*v, kMaxIndex)) {
      ctx_.fail(member(path, key), "expected a non-negative integer below 2^31");
    }
  }
  void check_bytes(const json& o, const char* key, const std::string& path, bool required) const {
    if (const json* v = find(o, key, path, required); v != nullptr && !is_uint(*v, kMaxByteValue)) {
      ctx_.fail(member(path, key), "expected a non-negative integer byte count");
    }
  }
  void check_number(const json& o, const char* key, const std::string& path, bool required) const {
    if (const json* v = find(o, key, path, required); v != nullptr && !v->is_number()) {
      ctx_.fail(member(path, key), "expected a number");
    }
  }
  void check_bool(const json& o, const char* key, const std::string& path) const {
    if (const json* v = find(o, key, path, false); v != nullptr && !v->is_boolean()) {
      ctx_.fail(member(path, key), "expected a boolean");
    }
  }
  void check_string(const json& o, const char* key, const std::string& path, bool required) const {
    if (const json* v = find(o, key, path, required); v != nullptr && !v->is_string()) {
      ctx_.fail(member(path, key), "expected a string");
    }
  }
  void check_object(const json& o, const char* key, const std::string& path) const {
    if (const json* v = find(o, key, path, false); v != nullptr && !v->is_object()) {
      ctx_.fail(member(path, key), "expected an object");
    }
  }
  /// An array of exactly `length` numbers (any length when 0).
  void check_number_array(const json& o, const char* key, const std::string& path, std::size_t length) const {
    const json* v = find(o, key, path, false);
    if (v == nullptr) return;
    if (!v->is_array()) ctx_.fail(member(path, key), "expected an array of numbers");
    if (length != 0 && v->size() != length) {
      ctx_.fail(member(path, key),
                "expected " + std::to_string(length) + " numbers, got " + std::to_string(v->size()));
    }
    for (std::size_t i = 0; i < v->size(); ++i) {
      if (!(*v)[i].is_number()) ctx_.fail(json_path(member(path, key), i), "expected a number");
    }
  }
  void check_uint_array(const json& o, const char* key, const std::string& path, bool required) const {
    const json* v = find(o, key, path, required);
    if (v == nullptr) return;
    if (!v->is_array()) ctx_.fail(member(path, key), "expected an array of indices");
    for (std::size_t i = 0; i < v->size(); ++i) {
      if (!is_uint((*v)[i], kMaxIndex))
        ctx_.fail(json_path(member(path, key), i), "expected a non-negative integer");
    }
  }
  void check_string_array(const json& o, const char* key, const std::string& path) const {
    const json* v = find(o, key, path, false);
    if (v == nullptr) return;
    if (!v->is_array()) ctx_.fail(member(path, key), "expected an array of strings");
    for (std::size_t i = 0; i < v->size(); ++i) {
      if (!(*v)[i].is_string()) ctx_.fail(json_path(member(path, key), i), "expected a string");
    }
  }
  /// Calls f(element, path) for every element of an array of objects.
  template <typename F>
  void for_each_object(const json& o, const char* key, const std::string& path, F f, bool required = false,
                       bool non_empty = false) const {
    const json* v = find(o, key, path, required);
    if (v == nullptr) return;
    const std::string p = member(path, key);
    if (!v->is_array()) ctx_.fail(p, "expected an array of objects");
    if (non_empty && v->empty()) ctx_.fail(p, "must not be empty");
    if (v->empty()) ctx_.warn(p, "empty array (omit it instead)");
    for (std::size_t i = 0; i < v->size(); ++i) {
      if (!(*v)[i].is_object()) ctx_.fail(json_path(p, i), "expected an object");
      f((*v)[i], json_path(p, i));
    }
  }
  /// An object whose every member is an index (primitive attributes, morph targets).
  void check_index_map(const json& v, const std::string& path) const {
    if (!v.is_object()) ctx_.fail(path, "expected an object of accessor indices");
    for (const auto& [name, value] : v.items()) {
      if (!is_uint(value, kMaxIndex)) ctx_.fail(member(path, name), "expected an accessor index");
    }
  }

  /// Every extension object used anywhere must be listed in extensionsUsed (warning otherwise).
  void check_declared_extensions(const json& root) const {
    std::vector<std::string> used;
    if (const auto it = root.find("extensionsUsed"); it != root.end()) {
      for (const auto& e : *it) used.push_back(e.get<std::string>());
    }
    std::vector<std::string> sorted = used;
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) {
      ctx_.warn("extensionsUsed", "lists an extension twice");
    }
    std::vector<std::string> reported;
    std::vector<const json*> stack{&root};
    while (!stack.empty()) {
      const json* v = stack.back();
      stack.pop_back();
      if (v->is_object()) {
        if (const auto ext = v->find("extensions"); ext != v->end() && ext->is_object()) {
          for (const auto& [name, value] : ext->items()) {
            if (std::find(used.begin(), used.end(), name) == used.end() &&
                std::find(reported.begin(), reported.end(), name) == reported.end()) {
              reported.push_back(name);
              ctx_.warn("extensionsUsed", "extension " + name + " is used but not declared");
            }
          }
        }
        for (const auto& [key, value] : v->items()) {
          if (value.is_structured() && key != "extras") stack.push_back(&value);
        }
      } else if (v->is_array()) {
        for (const auto& e : *v) {
          if (e.is_structured()) stack.push_back(&e);
        }
      }
    }
  }

  void check_asset(const json& root) const {
    const json* asset = find(root, "asset", "", true);
    if (!asset->is_object()) ctx_.fail("asset", "expected an object");
    check_string(*asset, "version", "asset", true);
    check_string(*asset, "minVersion", "asset", false);
    const std::string version = (*asset)["version"].get<std::string>();
    if (version.size() < 3 || version[0] != '2' || version[1] != '.') {
      ctx_.fail("asset.version", "unsupported glTF version '" + version + "' (need 2.x)");
    }
    if (version != "2.0") ctx_.warn("asset.version", "unknown minor version '" + version + "', read as 2.0");
    if (const auto it = asset->find("minVersion"); it != asset->end() && it->get<std::string>() > version) {
      ctx_.warn("asset.minVersion", "greater than asset.version");
    }
  }
  void check_node(const json& o, const std::string& p) const {
    check_uint_array(o, "children", p, false);
    if (const auto it = o.find("children"); it != o.end() && it->empty())
      ctx_.warn(p + ".children", "empty array");
    check_uint(o, "mesh", p, false);
    check_uint(o, "camera", p, false);
    check_uint(o, "skin", p, false);
    check_number_array(o, "matrix", p, 16);
    check_number_array(o, "rotation", p, 4);
    check_number_array(o, "scale", p, 3);
    check_number_array(o, "translation", p, 3);
    check_number_array(o, "weights", p, 0);
    check_string(o, "name", p, false);
    check_object(o, "extensions", p);
  }
  void check_mesh(const json& o, const std::string& p) const {
    for_each_object(
        o, "primitives", p,
        [&](const json& prim, const std::string& pp) {
          const json* attributes = find(prim, "attributes", pp, true);
          check_index_map(*attributes, member(pp, "attributes"));
          check_uint(prim, "indices", pp, false);
          check_uint(prim, "material", pp, false);
          check_uint(prim, "mode", pp, false);
          if (const json* targets = find(prim, "targets", pp, false); targets != nullptr) {
            if (!targets->is_array()) ctx_.fail(member(pp, "targets"), "expected an array of objects");
            for (std::size_t i = 0; i < targets->size(); ++i) {
              check_index_map((*targets)[i], json_path(member(pp, "targets"), i));
            }
          }
        },
        /*required=*/true, /*non_empty=*/true);
    check_number_array(o, "weights", p, 0);
    check_string(o, "name", p, false);
  }
  void check_accessor(const json& o, const std::string& p) const {
    check_uint(o, "bufferView", p, false);
    check_bytes(o, "byteOffset", p, false);
    if (o.contains("byteOffset") && !o.contains("bufferView")) {
      ctx_.warn(p + ".byteOffset", "given without a bufferView; ignored");
    }
    check_uint(o, "componentType", p, true);
    check_bool(o, "normalized", p);
    check_uint(o, "count", p, true);
    check_string(o, "type", p, true);
    check_number_array(o, "min", p, 0);
    check_number_array(o, "max", p, 0);
    if (const json* sparse = find(o, "sparse", p, false); sparse != nullptr) {
      const std::string sp = member(p, "sparse");
      if (!sparse->is_object()) ctx_.fail(sp, "expected an object");
      check_uint(*sparse, "count", sp, true);
      for (const char* part : {"indices", "values"}) {
        const json* v = find(*sparse, part, sp, true);
        const std::string vp = member(sp, part);
        if (!v->is_object()) ctx_.fail(vp, "expected an object");
        check_uint(*v, "bufferView", vp, true);
        check_uint(*v, "byteOffset", vp, false);
        if (std::string_view(part) == "indices") check_uint(*v, "componentType", vp, true);
      }
    }
  }
  void check_texture_info(const json& o, const char* key, const std::string& p) const {
    const json* v = find(o, key, p, false);
    if (v == nullptr) return;
    const std::string tp = member(p, key);
    if (!v->is_object()) ctx_.fail(tp, "expected an object");
    check_uint(*v, "index", tp, true);
    check_uint(*v, "texCoord", tp, false);
    check_number(*v, "scale", tp, false);
    check_number(*v, "strength", tp, false);
  }
  void check_material(const json& o, const std::string& p) const {
    if (const json* pbr = find(o, "pbrMetallicRoughness", p, false); pbr != nullptr) {
      const std::string pp = member(p, "pbrMetallicRoughness");
      if (!pbr->is_object()) ctx_.fail(pp, "expected an object");
      check_number_array(*pbr, "baseColorFactor", pp, 4);
      check_number(*pbr, "metallicFactor", pp, false);
      check_number(*pbr, "roughnessFactor", pp, false);
      check_texture_info(*pbr, "baseColorTexture", pp);
      check_texture_info(*pbr, "metallicRoughnessTexture", pp);
    }
    for (const char* key : {"normalTexture", "occlusionTexture", "emissiveTexture"})
      check_texture_info(o, key, p);
    check_number_array(o, "emissiveFactor", p, 3);
    check_string(o, "alphaMode", p, false);
    check_number(o, "alphaCutoff", p, false);
    check_bool(o, "doubleSided", p);
  }
  void check_camera(const json& o, const std::string& p) const {
    check_string(o, "type", p, true);
    const std::string type = o["type"].get<std::string>();
    if (type != "perspective" && type != "orthographic") {
      ctx_.fail(member(p, "type"), "expected \"perspective\" or \"orthographic\"");
    }
    const json* v = find(o, type.c_str(), p, true);
    const std::string tp = member(p, type);
    if (!v->is_object()) ctx_.fail(tp, "expected an object");
    if (type == "perspective") {
      check_number(*v, "yfov", tp, true);
      check_number(*v, "znear", tp, true);
      check_number(*v, "zfar", tp, false);
      check_number(*v, "aspectRatio", tp, false);
    } else {
      for (const char* key : {"xmag", "ymag", "zfar", "znear"}) check_number(*v, key, tp, true);
    }
  }
  void check_animation(const json& o, const std::string& p) const {
    for_each_object(
        o, "channels", p,
        [&](const json& c, const std::string& cp) {
          check_uint(c, "sampler", cp, true);
          const json* target = find(c, "target", cp, true);
          if (!target->is_object()) ctx_.fail(member(cp, "target"), "expected an object");
          check_uint(*target, "node", member(cp, "target"), false);
          check_string(*target, "path", member(cp, "target"), true);
        },
        true, true);
    for_each_object(
        o, "samplers", p,
        [&](const json& s, const std::string& sp) {
          check_uint(s, "input", sp, true);
          check_uint(s, "output", sp, true);
          check_string(s, "interpolation", sp, false);
        },
        true, true);
  }

  LoadContext& ctx_;
};

/// Replaces buffers without data by a 4-byte stand-in and detaches index accessors without a
/// bufferView (see PreparedDocument). Returns true when the JSON changed.
bool apply_rewrites(json& root, PreparedDocument& doc, const LoadContext& ctx) {
  bool changed = false;
  if (auto it = root.find("buffers"); it != root.end()) {
    for (std::size_t i = 0; i < it->size(); ++i) {
      json& buffer = (*it)[i];
      doc.buffer_declared_length.push_back(buffer["byteLength"].get<std::uint64_t>());
      const bool from_bin_chunk = doc.binary && i == 0 && doc.has_bin;
      if (doc.binary && i == 0 && !doc.has_bin && !buffer.contains("uri")) {
        ctx.fail("buffers[0]", "no uri and the GLB has no BIN chunk to hold its data");
      }
      const bool missing = !buffer.contains("uri") && !from_bin_chunk;
      doc.buffer_missing.push_back(missing);
      if (missing) {
        buffer["uri"] = "data:application/octet-stream;base64,AAAAAA==";
        buffer["byteLength"] = 4;
        changed = true;
      }
    }
  }
  // tinygltf hands image bufferViews to the image callback without a range check, so those
  // ranges are checked here, against the declared lengths tinygltf enforces on buffer data.
  if (auto images = root.find("images"); images != root.end()) {
    const auto views = root.find("bufferViews");
    for (std::size_t i = 0; i < images->size(); ++i) {
      const auto view_ref = (*images)[i].find("bufferView");
      if (view_ref == (*images)[i].end()) continue;
      const std::string p = json_path("images", i) + ".bufferView";
      const auto v = view_ref->get<std::uint64_t>();
      if (views == root.end() || v >= views->size())
        ctx.fail(p, "bufferView " + std::to_string(v) + " does not exist");
      const json& view = (*views)[v];
      const auto b = view["buffer"].get<std::uint64_t>();
      if (b >= doc.buffer_declared_length.size())
        ctx.fail(p, "its bufferView names a buffer that does not exist");
      if (doc.buffer_missing[b]) ctx.fail(p, "its buffer has no uri and hence no data");
      const std::uint64_t offset = view.value("byteOffset", std::uint64_t{0});
      const std::uint64_t length = view["byteLength"].get<std::uint64_t>();
      if (offset > doc.buffer_declared_length[b] || length > doc.buffer_declared_length[b] - offset) {
        ctx.fail(p, "its bufferView range exceeds buffer " + std::to_string(b));
      }
    }
  }
  const auto accessors = root.find("accessors");
  if (auto meshes = root.find("meshes"); meshes != root.end()) {
    for (std::size_t m = 0; m < meshes->size(); ++m) {
      json& prims = (*meshes)[m]["primitives"];
      for (std::size_t p = 0; p < prims.size(); ++p) {
        auto indices = prims[p].find("indices");
        if (indices == prims[p].end()) continue;
        const auto a = indices->get<std::uint64_t>();
        if (accessors == root.end() || a >= accessors->size()) {
          ctx.fail(json_path("meshes", m) + "." + json_path("primitives", p) + ".indices",
                   "accessor " + std::to_string(a) + " does not exist");
        }
        if ((*accessors)[a].contains("bufferView")) continue;
        doc.detached_indices[{static_cast<int>(m), static_cast<int>(p)}] = static_cast<int>(a);
        prims[p].erase(indices);
        changed = true;
      }
    }
  }
  return changed;
}

}  // namespace

PreparedDocument prepare_document(std::string_view json_text, bool binary, const GlbChunks* glb,
                                  LoadContext& ctx) {
  if (json_text.size() >= 3 && static_cast<unsigned char>(json_text[0]) == 0xEF &&
      static_cast<unsigned char>(json_text[1]) == 0xBB && static_cast<unsigned char>(json_text[2]) == 0xBF) {
    ctx.fail("", "JSON starts with a UTF-8 byte order mark (glTF forbids it)");
  }
  check_depth(json_text, ctx);
  if (!ctx.json_parse_charged) ctx.charge(kJsonParseBytesPerByte * json_text.size(), "", "parsing the JSON");
  json root;
  try {
    root = json::parse(json_text.begin(), json_text.end());
  } catch (const json::exception& e) {
    ctx.fail("", std::string("invalid JSON: ") + e.what());
  }
  SchemaChecker(ctx).check_root(root);

  PreparedDocument doc;
  doc.binary = binary;
  if (glb != nullptr) {
    doc.bin = glb->bin;
    doc.has_bin = glb->has_bin;
  }
  const bool uris_changed = check_uris(root, ctx);
  if (apply_rewrites(root, doc, ctx) || uris_changed) {
    ctx.charge(json_text.size(), "", "rewriting the JSON for tinygltf");
    doc.json_text = root.dump();
  } else {
    doc.json_text.assign(json_text);
  }
  return doc;
}

}  // namespace cullkit::gltf_detail
