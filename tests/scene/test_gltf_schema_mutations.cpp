// Proves the schema tables complete and the loader faithful to them (issue 16 item 4):
//  - the tables against the schema files themselves (../shared/reference/gltf-2.0): every
//    property, required list, type, enum, bound and item count of every object schema has its
//    row, and every row its schema property;
//  - a schema-driven mutator: a valid document holding every schema object is mutated, for every
//    row of every object type the tables define, into a wrong JSON type, a missing required
//    property, an out-of-range value, a wrong item count, duplicate elements, an unknown enum
//    value (on a used object and on an unused copy) and a broken object rule; plus a custom
//    property, a non-object extras and a non-object extension on every object. Each outcome is
//    asserted as the row says: refused with a LoadError at the mutated JSON path, or loaded with
//    a warning naming it. The mutator iterates the tables, so a new row is covered without a
//    new test.
#include "gltf_test_builder.hpp"
#include "test_data.hpp"

#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/gltf_schema.hpp>
#include <cullkit/scene/load_error.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace {

using cullkit::GltfJsonType;
using cullkit::GltfRuleSeverity;
using cullkit::GltfSchemaRule;
using nlohmann::json;

/// Schema objects without a site in the base document: a valid Draco primitive needs a
/// Draco-compressed buffer (its rows are still compared with the schema file below).
const std::set<std::string> kUnsited = {"mesh.primitive.KHR_draco_mesh_compression"};

std::vector<const GltfSchemaRule*> rules_of(std::string_view object) {
  std::vector<const GltfSchemaRule*> out;
  for (std::string_view o = object; !o.empty();) {
    for (const GltfSchemaRule& r : cullkit::gltf_schema_rules()) {
      if (r.object == o) out.push_back(&r);
    }
    std::string_view base;
    for (const auto& so : cullkit::gltf_schema_objects()) {
      if (so.name == o) base = so.base;
    }
    o = base;
  }
  return out;
}

bool is_object_type(const std::string& name) {
  for (const auto& so : cullkit::gltf_schema_objects()) {
    if (so.name == name) return true;
  }
  return false;
}

/// A valid document with at least one instance of every schema object (but kUnsited), loading
/// without a single warning.
json base_document() {
  cullkit::test::GltfBuilder b;
  const int pos = b.add_positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
  b.doc["bufferViews"][0]["target"] = 34962;
  const int idx = b.add_accessor(std::vector<std::uint16_t>{0, 1, 2, 0}, 5123, "SCALAR", 3);
  b.doc["bufferViews"][1]["target"] = 34963;
  b.doc["bufferViews"][1]["byteLength"] = 6;
  const int nrm = b.add_accessor(std::vector<float>{0, 0, 1, 0, 0, 1, 0, 0, 1}, 5126, "VEC3", 3);
  const int morph = b.add_positions({0, 0, 0.5f, 0, 0, 0.5f, 0, 0, 0.5f});
  // Sparse instance translations: 3 zeros with element 1 replaced.
  const int sparse_idx = b.add_view(std::vector<std::uint8_t>{1, 0, 0, 0}.data(), 1);
  const int sparse_val = b.add_view(std::vector<float>{2, 0, 0}.data(), 12);
  b.doc["accessors"].push_back(
      {{"componentType", 5126},
       {"type", "VEC3"},
       {"count", 3},
       {"sparse",
        {{"count", 1},
         {"indices", {{"bufferView", sparse_idx}, {"byteOffset", 0}, {"componentType", 5121}}},
         {"values", {{"bufferView", sparse_val}, {"byteOffset", 0}}}}}});
  const int translations = static_cast<int>(b.doc["accessors"].size() - 1);
  const int times = b.add_accessor(std::vector<float>{0, 1}, 5126, "SCALAR", 2);
  b.doc["accessors"][static_cast<std::size_t>(times)]["min"] = {0.0};
  b.doc["accessors"][static_cast<std::size_t>(times)]["max"] = {1.0};
  const int values = b.add_accessor(std::vector<float>{0, 0, 0, 1, 0, 0}, 5126, "VEC3", 2);
  const int ibm =
      b.add_accessor(std::vector<float>{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}, 5126, "MAT4", 1);
  const unsigned char png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  const int image_view = b.add_view(png, 8);
  json& d = b.doc;
  d["asset"] = {
      {"version", "2.0"}, {"minVersion", "2.0"}, {"generator", "cullkit test"}, {"copyright", "none"}};
  d["extensionsUsed"] = {"EXT_mesh_gpu_instancing"};
  d["extras"] = json::object();
  d["samplers"] = {
      {{"magFilter", 9729}, {"minFilter", 9987}, {"wrapS", 10497}, {"wrapT", 33071}, {"name", "s"}}};
  d["images"] = {{{"uri", "data:image/png;base64,iVBORw0KGgo="}},
                 {{"bufferView", image_view}, {"mimeType", "image/png"}}};
  d["textures"] = {{{"sampler", 0}, {"source", 0}}, {{"source", 1}}};
  d["materials"] = {{{"pbrMetallicRoughness",
                      {{"baseColorFactor", {1.0, 0.5, 0.5, 1.0}},
                       {"baseColorTexture", {{"index", 0}, {"texCoord", 0}}},
                       {"metallicFactor", 0.5},
                       {"roughnessFactor", 0.5},
                       {"metallicRoughnessTexture", {{"index", 1}}}}},
                     {"normalTexture", {{"index", 0}, {"scale", 1.0}}},
                     {"occlusionTexture", {{"index", 0}, {"strength", 0.5}}},
                     {"emissiveTexture", {{"index", 1}}},
                     {"emissiveFactor", {0.0, 0.0, 0.0}},
                     {"alphaMode", "MASK"},
                     {"alphaCutoff", 0.5},
                     {"doubleSided", true}}};
  d["cameras"] = {{{"type", "perspective"},
                   {"perspective", {{"aspectRatio", 1.5}, {"yfov", 0.8}, {"zfar", 100.0}, {"znear", 0.1}}}},
                  {{"type", "orthographic"},
                   {"orthographic", {{"xmag", 1.0}, {"ymag", 1.0}, {"zfar", 100.0}, {"znear", 0.0}}}}};
  d["meshes"] = {{{"primitives",
                   {{{"attributes", {{"POSITION", pos}, {"NORMAL", nrm}}},
                     {"indices", idx},
                     {"material", 0},
                     {"mode", 4},
                     {"targets", {{{"POSITION", morph}}}}}}},
                  {"weights", {0.5}}}};
  const json identity = {1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0};
  d["nodes"] = {
      {{"children", {1, 2}},
       {"translation", {1.0, 2.0, 3.0}},
       {"rotation", {0.0, 0.0, 0.0, 1.0}},
       {"scale", {1.0, 1.0, 1.0}},
       {"name", "root"}},
      {{"mesh", 0}, {"matrix", identity}, {"camera", 0}, {"weights", {0.5}}},
      {{"mesh", 0},
       {"camera", 1},
       {"extensions", {{"EXT_mesh_gpu_instancing", {{"attributes", {{"TRANSLATION", translations}}}}}}}},
      {{"name", "joint"}}};
  d["skins"] = {{{"joints", {3}}, {"inverseBindMatrices", ibm}, {"skeleton", 3}}};
  d["animations"] = {{{"channels", {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "translation"}}}}}},
                      {"samplers", {{{"input", times}, {"output", values}, {"interpolation", "LINEAR"}}}}}};
  d["scenes"] = {{{"nodes", {0, 3}}, {"name", "scene"}}};
  d["scene"] = 0;
  return json::parse(b.gltf());
}

/// Every (schema object, JSON pointer-ish path) instance in `doc`, in document order.
void collect_sites(const json& v, const std::string& object, const std::string& path,
                   std::vector<std::pair<std::string, std::string>>& sites) {
  sites.emplace_back(object, path);
  const auto member = [&](const std::string& key) { return path.empty() ? key : path + "." + key; };
  for (const GltfSchemaRule* r : rules_of(object)) {
    const auto it = v.find(std::string(r->property));
    if (it == v.end()) continue;
    const std::string p = member(std::string(r->property));
    if (r->type == GltfJsonType::object) collect_sites(*it, std::string(r->ref), p, sites);
    if (r->type == GltfJsonType::array && r->items == GltfJsonType::object) {
      for (std::size_t i = 0; i < it->size(); ++i)
        collect_sites((*it)[i], std::string(r->ref), p + "[" + std::to_string(i) + "]", sites);
    }
    if (r->type == GltfJsonType::extensions) {
      for (const auto& [name, ext] : it->items()) {
        if (is_object_type(object + "." + name))
          collect_sites(ext, object + "." + name, p + "." + name, sites);
      }
    }
  }
}

/// The JSON value at a loader path ("meshes[0].primitives[0]"; "" is the root).
json& at(json& doc, const std::string& path) {
  json* v = &doc;
  std::size_t i = 0;
  while (i < path.size()) {
    if (path[i] == '.') ++i;
    if (path[i] == '[') {
      const std::size_t close = path.find(']', i);
      v = &(*v)[std::stoul(path.substr(i + 1, close - i - 1))];
      i = close + 1;
    } else {
      const std::size_t end = path.find_first_of(".[", i);
      v = &(*v)[path.substr(i, end == std::string::npos ? std::string::npos : end - i)];
      i = end == std::string::npos ? path.size() : end;
    }
  }
  return *v;
}

struct Outcome {
  bool loaded{false};
  std::string error_path;
  std::string message;
  std::vector<std::string> warnings;
};

Outcome load(const json& doc) {
  Outcome o;
  const std::string text = doc.dump();
  try {
    const cullkit::Scene s = cullkit::load_gltf_from_memory(text.data(), text.size(), "", "mutant.gltf");
    o.loaded = true;
    o.warnings = s.warnings;
  } catch (const cullkit::LoadError& e) {
    o.error_path = e.json_path();
    o.message = e.what();
  }
  return o;
}

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.rfind(prefix, 0) == 0;
}

/// Counts of generated mutations by kind and outcome (printed for the report).
struct Tally {
  std::map<std::string, std::map<std::string, int>> counts;
  void add(const std::string& kind, const std::string& outcome) { ++counts[kind][outcome]; }
};

class Mutator {
 public:
  explicit Mutator(json base) : base_(std::move(base)) {}
  Tally tally;

  /// Asserts the mutant is refused at `path` (the error's JSON path starts with it).
  void expect_error(const json& mutant, const std::string& path, const std::string& kind,
                    const std::string& what) {
    const Outcome o = load(mutant);
    if (o.loaded) {
      ADD_FAILURE() << kind << " " << what << ": loaded, expected a LoadError at " << path;
    } else {
      EXPECT_TRUE(starts_with(o.error_path, path))
          << kind << " " << what << ": " << o.message << " (expected " << path << ")";
    }
    tally.add(kind, "refused");
  }
  /// Asserts the mutant loads with a warning naming `path`.
  void expect_warning(const json& mutant, const std::string& path, const std::string& kind,
                      const std::string& what) {
    const Outcome o = load(mutant);
    if (!o.loaded) {
      ADD_FAILURE() << kind << " " << what << ": refused (" << o.message << "), expected a warning at "
                    << path;
    } else {
      bool found = false;
      for (const std::string& w : o.warnings) found = found || starts_with(w, path);
      EXPECT_TRUE(found) << kind << " " << what << ": no warning at " << path;
    }
    tally.add(kind, "warning");
  }
  void expect(GltfRuleSeverity s, const json& mutant, const std::string& path, const std::string& kind,
              const std::string& what) {
    if (s == GltfRuleSeverity::error) {
      expect_error(mutant, path, kind, what);
    } else {
      expect_warning(mutant, path, kind, what);
    }
  }

  /// A value of a JSON type other than `t` (null when every type is allowed).
  static json wrong_type(GltfJsonType t) {
    switch (t) {
      case GltfJsonType::integer:
      case GltfJsonType::number:
      case GltfJsonType::id:
        return "not a number";
      case GltfJsonType::boolean:
        return "true";
      case GltfJsonType::string:
        return 7;
      case GltfJsonType::object:
      case GltfJsonType::id_map:
      case GltfJsonType::extensions:
        return json::array({1});
      case GltfJsonType::array:
        return json::object();
      case GltfJsonType::any:
        break;
    }
    return nullptr;
  }

  /// A valid scalar for a row (its current value when present).
  static json valid_scalar(const GltfSchemaRule& r, GltfJsonType t) {
    if (!std::isnan(r.minimum))
      return t == GltfJsonType::number ? json(r.minimum) : json(static_cast<std::int64_t>(r.minimum));
    if (!std::isnan(r.exclusive_minimum)) return r.exclusive_minimum + 1.0;
    return t == GltfJsonType::number ? json(0.5) : json(0);
  }

  void mutate_rule(const std::string& object, const std::string& site, const GltfSchemaRule& r) {
    const std::string prop(r.property);
    const std::string path = site.empty() ? prop : site + "." + prop;
    const std::string what = object + "." + prop + " at " + path;
    const bool present = at(base_, site).contains(prop);
    ++rows_mutated_;

    // Wrong JSON type (the property added when absent).
    if (const json bad = wrong_type(r.type); !bad.is_null()) {
      json m = base_;
      at(m, site)[prop] = bad;
      expect_error(m, path, "wrong type", what);
    }
    if (r.type == GltfJsonType::integer || r.type == GltfJsonType::id) {
      json m = base_;
      at(m, site)[prop] = 1.5;
      expect_error(m, path, "wrong type", what + " (1.5)");
    }
    // Missing required property.
    if (r.required) {
      json m = base_;
      at(m, site).erase(prop);
      expect_error(m, path, "missing", what);
    }
    // Ranges: scalars, or element 0 of number arrays.
    const bool scalar_number =
        r.type == GltfJsonType::integer || r.type == GltfJsonType::number || r.type == GltfJsonType::id;
    const bool number_array =
        r.type == GltfJsonType::array &&
        (r.items == GltfJsonType::integer || r.items == GltfJsonType::number || r.items == GltfJsonType::id);
    const GltfJsonType nt = scalar_number ? r.type : r.items;
    std::vector<std::pair<json, std::string>> out_of_range;
    const bool integral = nt != GltfJsonType::number;
    if (!std::isnan(r.minimum))
      out_of_range.emplace_back(integral ? json(r.minimum - 1) : json(r.minimum - 0.25), "below minimum");
    if (nt == GltfJsonType::id) out_of_range.emplace_back(json(-1), "negative index");
    if (!std::isnan(r.exclusive_minimum))
      out_of_range.emplace_back(json(r.exclusive_minimum), "at exclusive minimum");
    if (!std::isnan(r.maximum))
      out_of_range.emplace_back(integral ? json(r.maximum + 4) : json(r.maximum + 0.25), "above maximum");
    if (r.multiple_of != 0)
      out_of_range.emplace_back(json((std::isnan(r.minimum) ? 0 : r.minimum) + 1), "not a multiple");
    for (const auto& [value, why] : out_of_range) {
      json m = base_;
      std::string p = path;
      if (scalar_number) {
        at(m, site)[prop] = value;
      } else if (number_array) {
        json& arr = at(m, site)[prop];
        if (!present) arr = json::array();
        while (arr.size() < std::max<std::size_t>(r.min_items, 1)) arr.push_back(valid_scalar(r, r.items));
        arr[0] = value;
        p += "[0]";
      } else {
        continue;
      }
      const GltfRuleSeverity s =
          nt == GltfJsonType::id && why == "negative index" ? GltfRuleSeverity::error : r.severity;
      expect(s, m, p, "out of range", what + " (" + why + ")");
    }
    // Item counts.
    if (r.type == GltfJsonType::array || r.type == GltfJsonType::id_map) {
      std::vector<std::size_t> sizes;
      if (r.min_items > 0) sizes.push_back(r.min_items - 1);
      if (r.max_items > 0) sizes.push_back(r.max_items + 1);
      for (const std::size_t n : sizes) {
        json m = base_;
        json& target = at(m, site);
        json value = present ? target[prop] : json();
        if (r.type == GltfJsonType::id_map) {
          if (n != 0) continue;
          value = json::object();
        } else {
          json elements = value.is_array() ? value : json::array();
          if (elements.empty())
            elements.push_back(r.items == GltfJsonType::object ? json::object() : valid_scalar(r, r.items));
          json resized = json::array();
          for (std::size_t k = 0; k < n; ++k) resized.push_back(elements[std::min(k, elements.size() - 1)]);
          value = resized;
        }
        target[prop] = value;
        if (site.empty() && r.items == GltfJsonType::object) {
          // An emptied root collection breaks every reference into it: checked on its own.
          json minimal = {{"asset", {{"version", "2.0"}}}, {prop, value}};
          expect(r.count_severity, minimal, path, "item count", what + " (" + std::to_string(n) + " items)");
        } else {
          expect(r.count_severity, m, path, "item count", what + " (" + std::to_string(n) + " items)");
        }
      }
    }
    // Duplicate elements.
    if (r.unique_items && present) {
      json m = base_;
      json& arr = at(m, site)[prop];
      arr.push_back(arr[0]);
      expect(r.severity, m, path, "duplicate", what);
    }
    // Element of the wrong type.
    if (r.type == GltfJsonType::array) {
      const json bad = r.items == GltfJsonType::object ? json(5) : wrong_type(r.items);
      if (!bad.is_null()) {
        json m = base_;
        json& arr = at(m, site)[prop];
        if (!arr.is_array() || arr.empty()) {
          arr = json::array();
          while (arr.size() < std::max<std::size_t>(r.min_items, 1)) arr.push_back(valid_scalar(r, r.items));
        }
        arr[0] = bad;
        expect_error(m, path + "[0]", "wrong type", what + " (element)");
      }
    }
    if (r.type == GltfJsonType::id_map && present && !at(base_, site)[prop].empty()) {
      json m = base_;
      json& map = at(m, site)[prop];
      const std::string key = map.begin().key();
      map[key] = "x";
      expect_error(m, path + "." + key, "wrong type", what + " (member)");
    }
    // Version pattern.
    if (r.version_pattern) {
      for (const char* bad : {"2.0.0", "02.0", "x"}) {
        json m = base_;
        at(m, site)[prop] = bad;
        expect_error(m, path, "pattern", what + " (" + bad + ")");
      }
    }
    // Unknown enum value: on the base object (used), and on an unused copy of its root object.
    if (!r.enumeration.empty()) {
      const json unknown = r.type == GltfJsonType::string ? json("CULLKIT_UNKNOWN") : json(77777);
      json m = base_;
      at(m, site)[prop] = unknown;
      const Outcome o = load(m);
      bool warned = false;
      for (const std::string& w : o.warnings) warned = warned || starts_with(w, path);
      // Used: refused where it is used (never at the enum itself); unused here: a warning.
      EXPECT_TRUE(o.loaded ? warned : (o.error_path != path && !o.error_path.empty()))
          << "unknown enum " << what << ": " << (o.loaded ? "no warning" : o.message);
      tally.add("unknown enum (base object)", o.loaded ? "warning" : "refused where used");
      const std::size_t bracket = site.find('[');
      if (bracket != std::string::npos && site.find('.') > site.find(']')) {
        const std::string collection = site.substr(0, bracket);
        const std::size_t close = site.find(']');
        json u = base_;
        u[collection].push_back(at(base_, site.substr(0, close + 1)));
        const std::string copy =
            collection + "[" + std::to_string(u[collection].size() - 1) + "]" + site.substr(close + 1);
        at(u, copy)[prop] = unknown;
        expect_warning(u, copy + "." + prop, "unknown enum (unused copy)", what);
      }
    }
  }

  /// The site of `object` where rule `r` is best tested in isolation: one already holding `a`
  /// (or, for required_if, whose type is `a`), else the first.
  std::string rule_site(const cullkit::GltfObjectRule& r) const {
    std::string first;
    for (const auto& [obj, s] : sites_) {
      if (obj != r.object) continue;
      if (first.empty() && !s.empty()) first = s;
      const json& o = at(const_cast<json&>(base_), s);
      if (r.kind == cullkit::GltfObjectRuleKind::required_if ? o.value("type", "") == r.a
                                                             : o.contains(std::string(r.a))) {
        return s;
      }
    }
    return first;
  }

  void mutate_object_rules(const std::string& object) {
    for (const cullkit::GltfObjectRule& r : cullkit::gltf_object_rules()) {
      if (r.object != object) continue;
      const std::string site = rule_site(r);
      json m = base_;
      json& o = at(m, site);
      const std::string a(r.a);
      const std::string b(r.b);
      const auto valid_value = [&](const std::string& prop) -> json {
        for (const auto& [obj, s] : sites_) {
          if (obj == object && at(base_, s).contains(prop)) return at(base_, s)[prop];
        }
        for (const GltfSchemaRule* rule : rules_of(object)) {
          if (rule->property == prop) return valid_scalar(*rule, rule->type);
        }
        return 0;
      };
      std::string path = site;
      switch (r.kind) {
        case cullkit::GltfObjectRuleKind::dependency:
          if (!o.contains(a)) o[a] = valid_value(a);
          o.erase(b);
          path = site.empty() ? a : site + "." + a;
          break;
        case cullkit::GltfObjectRuleKind::not_both:
        case cullkit::GltfObjectRuleKind::exactly_one:
          if (!o.contains(a)) o[a] = valid_value(a);
          if (!o.contains(b)) o[b] = valid_value(b);
          if (site.empty()) path = a;
          break;
        case cullkit::GltfObjectRuleKind::required_if:
          if (!o.contains("type") || o["type"] != a) continue;
          o.erase(b);
          path = site + "." + b;
          break;
      }
      expect(r.severity, m, path, "object rule", object + " " + a + "/" + b + " at " + site);
      if (r.kind == cullkit::GltfObjectRuleKind::exactly_one) {
        json n = base_;
        at(n, site).erase(a);
        at(n, site).erase(b);
        expect(r.severity, n, site, "object rule", object + " neither " + a + " nor " + b + " at " + site);
      }
    }
  }

  void run() {
    collect_sites(base_, "glTF", "", sites_);
    std::set<std::string> seen;
    for (const auto& [object, site] : sites_) {
      if (!seen.insert(object).second) continue;  // the first site of each object type
      for (const GltfSchemaRule* r : rules_of(object)) mutate_rule(object, site, *r);
      mutate_object_rules(object);
      // A custom property, a non-object extras, an extension that is not an object, an unknown
      // optional extension.
      const std::string p = site.empty() ? "" : site + ".";
      json m = base_;
      at(m, site)["cullkitCustomProperty"] = 1;
      expect_warning(m, p + "cullkitCustomProperty", "custom property", object);
      m = base_;
      at(m, site)["extras"] = 3;
      expect_warning(m, p + "extras", "extras not an object", object);
      m = base_;
      at(m, site)["extensions"]["EXT_cullkit_test"] = 3;
      expect_error(m, p + "extensions.EXT_cullkit_test", "extension not an object", object);
      m = base_;
      at(m, site)["extensions"]["EXT_cullkit_test"] = json::object();
      m["extensionsUsed"].push_back("EXT_cullkit_test");
      const Outcome o = load(m);
      EXPECT_TRUE(o.loaded) << "unknown optional extension on " << object << ": " << o.message;
      tally.add("unknown optional extension", o.loaded ? "loaded" : "refused");
    }
    for (const auto& so : cullkit::gltf_schema_objects()) {
      const std::string name(so.name);
      if (name == "glTFProperty" || name == "glTFChildOfRootProperty" || kUnsited.count(name) != 0) continue;
      EXPECT_TRUE(seen.count(name) != 0) << "schema object " << name << " has no site in the base document";
    }
  }

  std::size_t rows_mutated() const { return rows_mutated_; }
  std::size_t object_types() const {
    std::set<std::string> s;
    for (const auto& [o, p] : sites_) s.insert(o);
    return s.size();
  }

 private:
  json base_;
  std::vector<std::pair<std::string, std::string>> sites_;
  std::size_t rows_mutated_{0};
};

TEST(GltfSchemaMutations, BaseDocumentLoadsWithoutWarnings) {
  const Outcome o = load(base_document());
  ASSERT_TRUE(o.loaded) << o.message;
  for (const std::string& w : o.warnings) ADD_FAILURE() << "warning on the base document: " << w;
}

TEST(GltfSchemaMutations, EveryRowOfEveryObjectIsEnforced) {
  Mutator m(base_document());
  m.run();
  int total = 0;
  for (const auto& [kind, outcomes] : m.tally.counts) {
    for (const auto& [outcome, n] : outcomes) {
      std::cout << "  " << kind << ": " << n << " " << outcome << "\n";
      total += n;
    }
  }
  std::cout << "  " << total << " mutations over " << m.rows_mutated() << " (object, rule) pairs of "
            << m.object_types() << " object types; table: " << cullkit::gltf_schema_rules().size()
            << " rules, " << cullkit::gltf_object_rules().size() << " object rules\n";
  EXPECT_GT(total, 300);
}

/// The schema's type of a property, in the table's terms.
GltfJsonType schema_type(const json& s) {
  if (s.contains("allOf") && s["allOf"][0].value("$ref", "") == "glTFid.schema.json") return GltfJsonType::id;
  if (s.value("$ref", "") == "glTFid.schema.json") return GltfJsonType::id;
  if (s.contains("allOf")) return GltfJsonType::object;
  if (s.contains("anyOf")) {
    for (const json& alt : s["anyOf"]) {
      if (alt.contains("type") && !alt.contains("const")) {
        const std::string t = alt["type"];
        return t == "integer" ? GltfJsonType::integer : GltfJsonType::string;
      }
    }
  }
  const std::string t = s.value("type", "");
  if (t == "integer") return GltfJsonType::integer;
  if (t == "number") return GltfJsonType::number;
  if (t == "boolean") return GltfJsonType::boolean;
  if (t == "string") return GltfJsonType::string;
  if (t == "array") return GltfJsonType::array;
  if (t == "object") return s.contains("additionalProperties") ? GltfJsonType::id_map : GltfJsonType::object;
  return GltfJsonType::any;
}

TEST(GltfSchemaMutations, TablesMatchTheSchemaFiles) {
  CULLKIT_REQUIRE_SHARED_DATA(shared);
  const auto root = shared / "reference" / "gltf-2.0";
  if (!std::filesystem::is_directory(root / "schema")) GTEST_SKIP() << "no glTF schema in " << root;
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(root / "schema")) files.push_back(e.path());
  for (const auto& e : std::filesystem::recursive_directory_iterator(root / "extensions")) {
    if (e.path().extension() == ".json") files.push_back(e.path());
  }
  int compared = 0;
  for (const auto& file : files) {
    std::string stem = file.filename().string();
    stem = stem.substr(0, stem.find(".schema.json"));
    if (stem == "extension" || stem == "extras" || stem == "glTFid") continue;  // types, not objects
    SCOPED_TRACE(stem);
    std::ifstream in(file);
    const json schema = json::parse(in);
    ASSERT_TRUE(is_object_type(stem)) << "schema object without a table entry";
    const std::vector<const GltfSchemaRule*> rules = rules_of(stem);
    std::set<std::string> required;
    for (const json& r : schema.value("required", json::array())) required.insert(r.get<std::string>());
    const json properties = schema.value("properties", json::object());
    for (const auto& [prop, s] : properties.items()) {
      const GltfSchemaRule* rule = nullptr;
      for (const GltfSchemaRule* r : rules) {
        if (r->property == prop) rule = r;
      }
      ASSERT_NE(rule, nullptr) << "property " << prop << " has no rule";
      ++compared;
      // Required lists are compared where the rule is declared (a derived schema lists an
      // inherited property as {} without repeating its base's "required").
      if (rule->object == stem) {
        EXPECT_EQ(rule->required, required.count(prop) != 0) << prop;
      }
      if (s.empty()) continue;  // inherited from a base schema ({} in the derived one)
      const GltfJsonType t = schema_type(s);
      if (t != GltfJsonType::any && prop != "extensions" && prop != "extras") {
        EXPECT_EQ(static_cast<int>(rule->type), static_cast<int>(t)) << prop;
      }
      // Enumerations: the consts of anyOf, in schema order.
      if (s.contains("anyOf")) {
        std::string consts;
        for (const json& alt : s["anyOf"]) {
          if (!alt.contains("const")) continue;
          if (!consts.empty()) consts += ' ';
          consts += alt["const"].is_string() ? alt["const"].get<std::string>() : alt["const"].dump();
        }
        EXPECT_EQ(rule->enumeration, consts) << prop;
      }
      const json& bounds = s.contains("items") && s["items"].is_object() ? s["items"] : s;
      const auto num = [](const json& j, const char* k) {
        return j.contains(k) ? j[k].get<double>() : std::numeric_limits<double>::quiet_NaN();
      };
      const auto same = [](double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; };
      const double min = num(bounds, "minimum");
      const double xmin = num(bounds, "exclusiveMinimum");
      const double max = num(bounds, "maximum");
      EXPECT_TRUE(same(rule->minimum, min) || (t == GltfJsonType::id && std::isnan(rule->minimum))) << prop;
      EXPECT_TRUE(same(rule->exclusive_minimum, xmin)) << prop;
      EXPECT_TRUE(same(rule->maximum, max)) << prop;
      const std::uint32_t min_items = s.value("minItems", s.value("minProperties", 0u));
      EXPECT_EQ(rule->min_items, min_items) << prop;
      EXPECT_EQ(rule->max_items, s.value("maxItems", 0u)) << prop;
      EXPECT_EQ(rule->unique_items, s.value("uniqueItems", false)) << prop;
      EXPECT_EQ(rule->multiple_of, s.value("multipleOf", 0u)) << prop;
      EXPECT_EQ(rule->version_pattern, s.contains("pattern")) << prop;
    }
    // Every rule declared on this object is a schema property.
    for (const GltfSchemaRule& r : cullkit::gltf_schema_rules()) {
      if (r.object == stem) {
        EXPECT_TRUE(properties.contains(std::string(r.property))) << r.property;
      }
    }
    // Object-level rules: dependencies, not-required-together, oneOf-required.
    std::set<std::string> expected;
    const json dependencies = schema.value("dependencies", json::object());
    for (const auto& [a, deps] : dependencies.items()) {
      for (const json& b : deps) expected.insert("dependency " + a + " " + b.get<std::string>());
    }
    if (schema.contains("not")) {
      std::vector<json> alts;
      if (schema["not"].contains("anyOf")) {
        for (const json& alt : schema["not"]["anyOf"]) alts.push_back(alt);
      } else {
        alts.push_back(schema["not"]);
      }
      for (const json& alt : alts) {
        expected.insert("not_both " + alt["required"][0].get<std::string>() + " " +
                        alt["required"][1].get<std::string>());
      }
    }
    if (schema.contains("oneOf")) {
      expected.insert("exactly_one " + schema["oneOf"][0]["required"][0].get<std::string>() + " " +
                      schema["oneOf"][1]["required"][0].get<std::string>());
    }
    std::set<std::string> actual;
    for (const cullkit::GltfObjectRule& r : cullkit::gltf_object_rules()) {
      if (r.object != stem || r.kind == cullkit::GltfObjectRuleKind::required_if) continue;
      const char* kinds[] = {"dependency", "not_both", "exactly_one", "required_if"};
      actual.insert(std::string(kinds[static_cast<int>(r.kind)]) + " " + std::string(r.a) + " " +
                    std::string(r.b));
    }
    EXPECT_EQ(actual, expected);
  }
  std::cout << "  " << compared << " schema properties compared with their rules\n";
  EXPECT_GT(compared, 150);
}

}  // namespace
