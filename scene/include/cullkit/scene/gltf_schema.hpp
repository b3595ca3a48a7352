#pragma once
// The glTF 2.0 JSON schema as the loader checks it (docs/gltf.md, "Structural validation"): one
// row per property of every schema object, one row per object-level constraint. The loader's
// interpreter walks a document against these tables only, so a rule added here is checked
// everywhere and covered by the schema-driven mutation test.
#include <cstdint>
#include <limits>
#include <span>
#include <string_view>

namespace cullkit {

/// The JSON type a glTF property must have.
enum class GltfJsonType : std::uint8_t {
  any,         ///< Any JSON value (extras: "MAY have any type", warned when not an object).
  integer,     ///< A number with no fractional part (JSON Schema "integer"; 2.0 counts).
  number,      ///< Any JSON number.
  boolean,     ///< true or false.
  string,      ///< A JSON string.
  object,      ///< An object checked as schema object `GltfSchemaRule::ref`.
  array,       ///< An array whose elements have type `GltfSchemaRule::items`.
  id,          ///< glTFid: an integer >= 0 (below 2^31 in this loader).
  id_map,      ///< An object whose every member is a glTFid (attributes, morph targets).
  extensions,  ///< An object of objects; a member named N is checked as schema object "OWNER.N".
};

/// What a broken rule costs: refusal, or a warning and the value ignored or sanitised.
enum class GltfRuleSeverity : std::uint8_t {
  error,    ///< LoadError naming the JSON path.
  warning,  ///< A warning in Scene::warnings naming the JSON path; the file loads.
};

/// Largest integer of a property (an implementation limit, not a schema rule).
enum class GltfIntegerLimit : std::uint8_t {
  int32,  ///< Below 2^31 (tinygltf stores these in int).
  int53,  ///< Below 2^53 (byte counts and offsets; exact in a double).
};

/// One property of one schema object (a line of the schema's "properties").
struct GltfSchemaRule {
  std::string_view object;    ///< Schema object, as the schema file's stem: "accessor", "mesh.primitive".
  std::string_view property;  ///< Property name.
  GltfJsonType type{GltfJsonType::any};   ///< Required JSON type.
  bool required{false};                   ///< Listed in the schema's "required".
  std::string_view ref{};                 ///< Schema object of an object property or of array elements.
  GltfJsonType items{GltfJsonType::any};  ///< Element type of an array.
  /// Known values, space separated ("" = any). The schema allows other values (anyOf with a
  /// bare type): an unknown one is a warning (glTF-Validator VALUE_NOT_IN_LIST).
  std::string_view enumeration{};
  double minimum{std::numeric_limits<double>::quiet_NaN()};  ///< Inclusive (each element of an array).
  double exclusive_minimum{std::numeric_limits<double>::quiet_NaN()};  ///< Exclusive (NaN: none).
  double maximum{std::numeric_limits<double>::quiet_NaN()};  ///< Inclusive (each element of an array).
  std::uint32_t min_items{0};    ///< Array minItems, object minProperties (0: none).
  std::uint32_t max_items{0};    ///< Array maxItems (0: none).
  bool unique_items{false};      ///< Array uniqueItems.
  std::uint32_t multiple_of{0};  ///< Integer multipleOf (0: none).
  /// Severity of range and uniqueness violations (a wrong type or a missing required property
  /// is always an error).
  GltfRuleSeverity severity{GltfRuleSeverity::error};
  GltfRuleSeverity count_severity{GltfRuleSeverity::error};  ///< Severity of min/max item violations.
  GltfIntegerLimit limit{GltfIntegerLimit::int32};           ///< Largest integer accepted.
  bool version_pattern{false};  ///< The asset version pattern ^(0|[1-9][0-9]{0,8})\.(0|[1-9][0-9]{0,8})$.
};

/// Kinds of object-level constraints.
enum class GltfObjectRuleKind : std::uint8_t {
  dependency,   ///< "dependencies": `a` present needs `b` present.
  not_both,     ///< "not": {"required": [a, b]}: `a` and `b` are not both present.
  exactly_one,  ///< "oneOf" of required: exactly one of `a` and `b` present.
  required_if,  ///< Specification text: property `b` required when property "type" equals `a`.
};

/// One object-level constraint of a schema object.
struct GltfObjectRule {
  std::string_view object;                             ///< Schema object.
  GltfObjectRuleKind kind;                             ///< What is checked.
  std::string_view a;                                  ///< First property (required_if: the value of "type").
  std::string_view b;                                  ///< Second property.
  GltfRuleSeverity severity{GltfRuleSeverity::error};  ///< What a violation costs.
};

/// One schema object and the object whose properties it inherits (the schema's allOf $ref).
struct GltfSchemaObject {
  std::string_view name;  ///< Schema file stem: "glTF", "accessor.sparse", "node.EXT_mesh_gpu_instancing".
  std::string_view base;  ///< "glTFProperty", "glTFChildOfRootProperty", "textureInfo" or "" (none).
};

/// Every property rule, grouped by object (schema order).
[[nodiscard]] std::span<const GltfSchemaRule> gltf_schema_rules() noexcept;
/// Every object-level rule.
[[nodiscard]] std::span<const GltfObjectRule> gltf_object_rules() noexcept;
/// Every schema object (the root is "glTF").
[[nodiscard]] std::span<const GltfSchemaObject> gltf_schema_objects() noexcept;

}  // namespace cullkit
