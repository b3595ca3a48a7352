// The interpreter of the schema tables (gltf_schema_table.cpp): walks the JSON document from the
// root object "glTF", checks every property of every object against its rows (type, required,
// enum, ranges, item counts, uniqueness, multipleOf, the version pattern) and every object rule
// (dependencies, not/oneOf, required_if), and warns about properties the schema does not define.
// Errors throw LoadError at the JSON path; warnings name it too.
#include "gltf_internal.hpp"

#include <cullkit/scene/gltf_schema.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace cullkit::gltf_detail {

namespace {

using nlohmann::json;

std::string member(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

/// The text an enumeration lists for a value (integers in decimal, strings as they are).
std::string enum_text(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_unsigned()) return std::to_string(v.get<std::uint64_t>());
  if (v.is_number_integer()) return std::to_string(v.get<std::int64_t>());
  return v.dump();
}

bool in_enumeration(std::string_view list, const std::string& value) {
  std::size_t start = 0;
  while (start < list.size()) {
    std::size_t end = list.find(' ', start);
    if (end == std::string_view::npos) end = list.size();
    if (list.substr(start, end - start) == value) return true;
    start = end + 1;
  }
  return false;
}

/// ^(0|[1-9][0-9]{0,8})\.(0|[1-9][0-9]{0,8})$ without <regex>.
bool matches_version(const std::string& s) {
  const std::size_t dot = s.find('.');
  const auto part = [](std::string_view p) {
    if (p.empty() || p.size() > 9) return false;
    if (!std::all_of(p.begin(), p.end(), [](char c) { return c >= '0' && c <= '9'; })) return false;
    return p == "0" || p[0] != '0';
  };
  return dot != std::string::npos && part(std::string_view(s).substr(0, dot)) &&
         part(std::string_view(s).substr(dot + 1));
}

std::string format_number(double v) {
  std::string s = std::to_string(v);
  while (s.size() > 1 && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

class SchemaInterpreter {
 public:
  explicit SchemaInterpreter(LoadContext& ctx) : ctx_(ctx) {
    for (const GltfSchemaObject& o : gltf_schema_objects()) bases_[o.name] = o.base;
    for (const GltfSchemaRule& r : gltf_schema_rules()) rules_[r.object].push_back(&r);
    for (const GltfObjectRule& r : gltf_object_rules()) object_rules_[r.object].push_back(&r);
  }

  /// Checks the root; returns true when a value was normalised (an integral double made integer).
  bool run(json& root) {
    if (!root.is_object()) ctx_.fail("", "the JSON root is not an object");
    check_object(root, "glTF", "");
    return changed_;
  }

 private:
  void report(GltfRuleSeverity severity, const std::string& path, const std::string& text) const {
    if (severity == GltfRuleSeverity::error) ctx_.fail(path, text);
    ctx_.warn(path, text);
  }

  /// The rules of `object` and of its bases (the schema's allOf chain).
  std::vector<const GltfSchemaRule*> rules_of(std::string_view object) const {
    std::vector<const GltfSchemaRule*> out;
    for (std::string_view o = object; !o.empty();) {
      if (const auto it = rules_.find(o); it != rules_.end())
        out.insert(out.end(), it->second.begin(), it->second.end());
      const auto b = bases_.find(o);
      o = b == bases_.end() ? std::string_view{} : b->second;
    }
    return out;
  }

  void check_object(json& o, std::string_view object, const std::string& path) {
    const std::vector<const GltfSchemaRule*> rules = rules_of(object);
    for (const GltfSchemaRule* r : rules) {
      const auto it = o.find(std::string(r->property));
      if (it == o.end()) {
        if (r->required) ctx_.fail(member(path, r->property), "required property is missing");
        continue;
      }
      check_value(*it, *r, member(path, r->property), path, object);
    }
    for (const auto& item : o.items()) {
      const std::string& key = item.key();  // not a structured binding: clang 14 cannot capture one
      const bool known = std::any_of(rules.begin(), rules.end(),
                                     [&](const GltfSchemaRule* r) { return r->property == key; });
      if (!known) {
        ctx_.warn(member(path, key), "unexpected property (not defined by the glTF 2.0 schema for " +
                                         std::string(object) + "); ignored");
      }
    }
    if (const auto it = object_rules_.find(object); it != object_rules_.end()) {
      for (const GltfObjectRule* r : it->second) check_object_rule(o, *r, path);
    }
  }

  void check_object_rule(const json& o, const GltfObjectRule& r, const std::string& path) const {
    const bool a = o.contains(std::string(r.a));
    const bool b = o.contains(std::string(r.b));
    const std::string as(r.a);
    const std::string bs(r.b);
    switch (r.kind) {
      case GltfObjectRuleKind::dependency:
        if (a && !b) report(r.severity, member(path, as), "requires " + bs + ", which is missing");
        break;
      case GltfObjectRuleKind::not_both:
        if (a && b)
          report(r.severity, path.empty() ? as : path, as + " and " + bs + " must not both be defined");
        break;
      case GltfObjectRuleKind::exactly_one:
        if (a == b) report(r.severity, path, "exactly one of " + as + " and " + bs + " must be defined");
        break;
      case GltfObjectRuleKind::required_if: {
        const auto type = o.find("type");
        if (type != o.end() && type->is_string() && type->get_ref<const std::string&>() == r.a && !b) {
          report(r.severity, member(path, bs), "required when type is \"" + as + "\" but missing");
        }
        break;
      }
    }
  }

  /// An integer value (an integral double is normalised in place): returns false when `v` is not.
  bool as_integer(json& v, double& out) {
    if (v.is_number_unsigned()) {
      out = static_cast<double>(v.get<std::uint64_t>());
      return true;
    }
    if (v.is_number_integer()) {
      out = static_cast<double>(v.get<std::int64_t>());
      return true;
    }
    if (v.is_number_float()) {
      const double d = v.get<double>();
      // JSON Schema counts 2.0 as an integer; tinygltf does not, so it is rewritten as 2.
      if (std::isfinite(d) && d == std::floor(d) && std::abs(d) < 9007199254740992.0) {
        v = static_cast<std::int64_t>(d);
        changed_ = true;
        out = d;
        return true;
      }
    }
    return false;
  }

  /// Type of one scalar (or structured) value; returns its number for range checks.
  void check_scalar(json& v, GltfJsonType type, const GltfSchemaRule& r, const std::string& path,
                    std::string_view owner) {
    switch (type) {
      case GltfJsonType::any:
        if (r.property == "extras" && !v.is_object()) {
          ctx_.warn(path, "extras should be an object (the specification recommends key/value pairs)");
        }
        return;
      case GltfJsonType::boolean:
        if (!v.is_boolean()) ctx_.fail(path, "expected a boolean");
        return;
      case GltfJsonType::string:
        if (!v.is_string()) ctx_.fail(path, "expected a string");
        if (r.version_pattern && !matches_version(v.get_ref<const std::string&>())) {
          ctx_.fail(path, "'" + v.get<std::string>() + "' is not a version of the form MAJOR.MINOR");
        }
        return;
      case GltfJsonType::object:
        if (!v.is_object()) ctx_.fail(path, "expected an object");
        check_object(v, r.ref, path);
        return;
      case GltfJsonType::id_map:
        if (!v.is_object()) ctx_.fail(path, "expected an object of glTF indices");
        for (auto& [name, value] : v.items()) check_id(value, member(path, name));
        return;
      case GltfJsonType::extensions:
        if (!v.is_object()) ctx_.fail(path, "expected an object (extensions are an object of objects)");
        for (auto& [name, value] : v.items()) {
          const std::string p = member(path, name);
          if (!value.is_object()) ctx_.fail(p, "an extension must be a JSON object");
          const std::string ext_object = std::string(owner) + "." + name;
          if (bases_.count(ext_object) != 0) check_object(value, ext_object, p);
        }
        return;
      case GltfJsonType::id:
        check_id(v, path);
        return;
      case GltfJsonType::integer:
      case GltfJsonType::number:
      case GltfJsonType::array:
        return;  // handled by the caller
    }
  }

  void check_id(json& v, const std::string& path) {
    double d = 0.0;
    if (!as_integer(v, d) || d < 0.0) ctx_.fail(path, "expected a glTF index (a non-negative integer)");
    if (d > static_cast<double>(std::numeric_limits<int>::max())) {
      ctx_.fail(path, "index " + format_number(d) + " is beyond this loader's limit of 2^31 - 1");
    }
  }

  /// A number against the rule's minimum, exclusive minimum, maximum and multipleOf.
  void check_range(double d, const GltfSchemaRule& r, const std::string& path) const {
    if (!std::isnan(r.minimum) && !(d >= r.minimum)) {
      report(r.severity, path, format_number(d) + " is below the minimum " + format_number(r.minimum));
    }
    if (!std::isnan(r.exclusive_minimum) && !(d > r.exclusive_minimum)) {
      report(r.severity, path,
             format_number(d) + " must be greater than " + format_number(r.exclusive_minimum));
    }
    if (!std::isnan(r.maximum) && !(d <= r.maximum)) {
      report(r.severity, path, format_number(d) + " is above the maximum " + format_number(r.maximum));
    }
    if (r.multiple_of != 0 && std::fmod(d, static_cast<double>(r.multiple_of)) != 0.0) {
      report(r.severity, path, format_number(d) + " is not a multiple of " + std::to_string(r.multiple_of));
    }
  }

  void check_number_like(json& v, GltfJsonType type, const GltfSchemaRule& r, const std::string& path) {
    double d = 0.0;
    if (type == GltfJsonType::integer) {
      if (!as_integer(v, d)) ctx_.fail(path, "expected an integer");
      const double limit = r.limit == GltfIntegerLimit::int32
                               ? static_cast<double>(std::numeric_limits<int>::max())
                               : 9007199254740992.0;
      if (std::abs(d) > limit) {
        ctx_.fail(path, format_number(d) + " is beyond this loader's limit of " +
                            (r.limit == GltfIntegerLimit::int32 ? "2^31 - 1" : "2^53"));
      }
    } else {
      if (!v.is_number()) ctx_.fail(path, "expected a number");
      d = v.get<double>();
      if (!std::isfinite(d)) ctx_.fail(path, "number out of range (not finite)");
    }
    check_range(d, r, path);
  }

  void check_value(json& v, const GltfSchemaRule& r, const std::string& path, const std::string& owner_path,
                   std::string_view owner) {
    (void)owner_path;
    if (r.type == GltfJsonType::integer || r.type == GltfJsonType::number) {
      check_number_like(v, r.type, r, path);
    } else if (r.type == GltfJsonType::array) {
      check_array(v, r, path);
      return;
    } else {
      check_scalar(v, r.type, r, path, owner);
    }
    if (!r.enumeration.empty() && !in_enumeration(r.enumeration, enum_text(v))) {
      ctx_.warn(path, "unknown value " + v.dump() + " (known: " + std::string(r.enumeration) +
                          "); refused only where it is used");
    }
    if (r.type == GltfJsonType::id_map && r.min_items != 0 && v.size() < r.min_items) {
      report(r.count_severity, path, "must have at least " + std::to_string(r.min_items) + " member(s)");
    }
  }

  void check_array(json& v, const GltfSchemaRule& r, const std::string& path) {
    if (!v.is_array()) ctx_.fail(path, "expected an array");
    if (r.min_items != 0 && v.size() < r.min_items) {
      report(r.count_severity, path,
             v.empty() ? std::string("empty array (omit it instead)")
                       : "has " + std::to_string(v.size()) + " elements, needs at least " +
                             std::to_string(r.min_items));
    }
    if (r.max_items != 0 && v.size() > r.max_items) {
      report(r.count_severity, path,
             "has " + std::to_string(v.size()) + " elements, at most " + std::to_string(r.max_items) +
                 " allowed");
    }
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::string p = json_path(path, i);
      json& e = v[i];
      if (r.items == GltfJsonType::integer || r.items == GltfJsonType::number) {
        check_number_like(e, r.items, r, p);
      } else if (r.items == GltfJsonType::object) {
        if (!e.is_object()) ctx_.fail(p, "expected an object");
        check_object(e, r.ref, p);
      } else {
        check_scalar(e, r.items, r, p, r.ref);
      }
    }
    if (r.unique_items && v.size() > 1) {
      std::vector<std::string> seen;
      seen.reserve(v.size());
      for (const json& e : v) seen.push_back(e.dump());
      std::sort(seen.begin(), seen.end());
      if (const auto d = std::adjacent_find(seen.begin(), seen.end()); d != seen.end()) {
        report(r.severity, path, "lists " + *d + " more than once (elements must be unique)");
      }
    }
  }

  LoadContext& ctx_;
  std::unordered_map<std::string_view, std::string_view> bases_;
  std::unordered_map<std::string_view, std::vector<const GltfSchemaRule*>> rules_;
  std::unordered_map<std::string_view, std::vector<const GltfObjectRule*>> object_rules_;
  bool changed_{false};
};

}  // namespace

bool check_schema(nlohmann::json& root, LoadContext& ctx) {
  return SchemaInterpreter(ctx).run(root);
}

bool schema_enum_known(std::string_view object, std::string_view property, const nlohmann::json& value) {
  for (const GltfSchemaRule& r : gltf_schema_rules()) {
    if (r.object == object && r.property == property) {
      return r.enumeration.empty() || in_enumeration(r.enumeration, enum_text(value));
    }
  }
  return true;
}

}  // namespace cullkit::gltf_detail
