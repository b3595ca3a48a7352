// The JSON before tinygltf sees it: parsed (BOM and nesting depth refused first), checked against
// the schema tables (gltf_schema_check.cpp) and the root's semantic rules, then rewritten where
// tinygltf would refuse a file the specification accepts (see PreparedDocument).
#include "gltf_internal.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <limits>

namespace cullkit::gltf_detail {

namespace {

using nlohmann::json;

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

/// Semantic rules of the root the schema cannot state: the major version, minVersion against
/// version, and extensions used in the document but not declared in extensionsUsed.
void check_asset_and_extensions(const json& root, LoadContext& ctx) {
  const std::string version = root["asset"]["version"].get<std::string>();
  if (version.rfind("2.", 0) != 0) {
    ctx.fail("asset.version", "unsupported glTF version '" + version + "' (need 2.x)");
  }
  if (version != "2.0") ctx.warn("asset.version", "unknown minor version '" + version + "', read as 2.0");
  if (const auto it = root["asset"].find("minVersion"); it != root["asset"].end()) {
    const std::string min = it->get<std::string>();
    const auto parts = [](const std::string& v) {
      const std::size_t dot = v.find('.');
      return std::pair<unsigned long, unsigned long>(std::stoul(v.substr(0, dot)),
                                                     std::stoul(v.substr(dot + 1)));
    };
    if (parts(min) > parts(version)) ctx.warn("asset.minVersion", "greater than asset.version");
  }
  std::vector<std::string> used;
  if (const auto it = root.find("extensionsUsed"); it != root.end()) {
    for (const auto& e : *it) used.push_back(e.get<std::string>());
  }
  if (const auto it = root.find("extensionsRequired"); it != root.end()) {
    for (std::size_t i = 0; i < it->size(); ++i) {
      if (std::find(used.begin(), used.end(), (*it)[i].get<std::string>()) == used.end()) {
        ctx.warn(json_path("extensionsRequired", i), "not listed in extensionsUsed");
      }
    }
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
            ctx.warn("extensionsUsed", "extension " + name + " is used but not declared");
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

/// Objects with unknown enum values that tinygltf refuses to parse (an accessor's componentType
/// or type, a sparse index type, a camera type) become inert stand-ins it accepts; the document
/// remembers them so that any use is an error naming the original problem. Returns true when
/// the JSON changed.
bool neutralise_unknown_enums(json& root, PreparedDocument& doc) {
  bool changed = false;
  if (auto accessors = root.find("accessors"); accessors != root.end()) {
    doc.unreadable_accessors.assign(accessors->size(), std::string());
    for (std::size_t i = 0; i < accessors->size(); ++i) {
      json& a = (*accessors)[i];
      std::string why;
      if (!schema_enum_known("accessor", "componentType", a["componentType"])) {
        why = "its componentType " + a["componentType"].dump() + " is unknown";
      } else if (!schema_enum_known("accessor", "type", a["type"])) {
        why = "its type " + a["type"].dump() + " is unknown";
      } else if (const auto sparse = a.find("sparse");
                 sparse != a.end() && !schema_enum_known("accessor.sparse.indices", "componentType",
                                                         (*sparse)["indices"]["componentType"])) {
        why = "its sparse indices componentType " + (*sparse)["indices"]["componentType"].dump() +
              " is unknown";
      }
      if (why.empty()) continue;
      doc.unreadable_accessors[i] = why;
      a = json{{"componentType", 5126}, {"type", "SCALAR"}, {"count", a["count"]}};
      changed = true;
    }
  }
  if (auto cameras = root.find("cameras"); cameras != root.end()) {
    doc.unknown_cameras.assign(cameras->size(), false);
    for (std::size_t i = 0; i < cameras->size(); ++i) {
      json& c = (*cameras)[i];
      if (schema_enum_known("camera", "type", c["type"])) continue;
      doc.unknown_cameras[i] = true;
      c = json{{"type", "perspective"}, {"perspective", {{"yfov", 1.0}, {"znear", 1.0}}}};
      changed = true;
    }
  }
  return changed;
}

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
  const bool normalised = check_schema(root, ctx);
  check_asset_and_extensions(root, ctx);

  PreparedDocument doc;
  doc.binary = binary;
  if (glb != nullptr) {
    doc.bin = glb->bin;
    doc.has_bin = glb->has_bin;
  }
  const bool uris_changed = check_uris(root, ctx);
  const bool enums_changed = neutralise_unknown_enums(root, doc);
  if (apply_rewrites(root, doc, ctx) || uris_changed || enums_changed || normalised) {
    ctx.charge(json_text.size(), "", "rewriting the JSON for tinygltf");
    doc.json_text = root.dump();
  } else {
    doc.json_text.assign(json_text);
  }
  return doc;
}

}  // namespace cullkit::gltf_detail
