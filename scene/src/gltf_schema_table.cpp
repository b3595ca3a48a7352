// The glTF 2.0 JSON schema (../shared/reference/gltf-2.0/schema/*.schema.json, plus
// KHR_draco_mesh_compression's primitive schema and EXT_mesh_gpu_instancing's node object, the
// extension objects cullkit reads) as tables, one line per property in schema order. Adding a
// rule is one line; gltf_schema_check.cpp interprets the tables and
// tests/scene/test_gltf_schema_mutations.cpp mutates every row and compares the rows against the
// schema files themselves.
//
// Severity (docs/gltf.md): a wrong JSON type or a missing required property is always an error.
// Unknown enum values are warnings (the schema's anyOf allows them; glTF-Validator reports
// VALUE_NOT_IN_LIST as a warning). Range and item-count violations are errors where they bear on
// geometry or indices, warnings where the loader ignores or sanitises the value (materials,
// camera parameters, empty collections) - every one is a glTF-Validator error, so either choice
// is within the specification's "error" class.
#include <cullkit/scene/gltf_schema.hpp>

namespace cullkit {

namespace {

using enum GltfJsonType;
constexpr GltfRuleSeverity kWarn = GltfRuleSeverity::warning;
constexpr GltfIntegerLimit k53 = GltfIntegerLimit::int53;

// clang-format off
constexpr GltfSchemaObject kObjects[] = {
    {"glTFProperty", ""},
    {"glTFChildOfRootProperty", "glTFProperty"},
    {"glTF", "glTFProperty"},
    {"accessor", "glTFChildOfRootProperty"},
    {"accessor.sparse", "glTFProperty"},
    {"accessor.sparse.indices", "glTFProperty"},
    {"accessor.sparse.values", "glTFProperty"},
    {"animation", "glTFChildOfRootProperty"},
    {"animation.channel", "glTFProperty"},
    {"animation.channel.target", "glTFProperty"},
    {"animation.sampler", "glTFProperty"},
    {"asset", "glTFProperty"},
    {"buffer", "glTFChildOfRootProperty"},
    {"bufferView", "glTFChildOfRootProperty"},
    {"camera", "glTFChildOfRootProperty"},
    {"camera.orthographic", "glTFProperty"},
    {"camera.perspective", "glTFProperty"},
    {"image", "glTFChildOfRootProperty"},
    {"material", "glTFChildOfRootProperty"},
    {"material.normalTextureInfo", "textureInfo"},
    {"material.occlusionTextureInfo", "textureInfo"},
    {"material.pbrMetallicRoughness", "glTFProperty"},
    {"mesh", "glTFChildOfRootProperty"},
    {"mesh.primitive", "glTFProperty"},
    {"node", "glTFChildOfRootProperty"},
    {"sampler", "glTFChildOfRootProperty"},
    {"scene", "glTFChildOfRootProperty"},
    {"skin", "glTFChildOfRootProperty"},
    {"texture", "glTFChildOfRootProperty"},
    {"textureInfo", "glTFProperty"},
    {"mesh.primitive.KHR_draco_mesh_compression", "glTFProperty"},
    {"node.EXT_mesh_gpu_instancing", "glTFProperty"},
};

constexpr GltfSchemaRule kRules[] = {
    {.object = "glTFProperty", .property = "extensions", .type = extensions},
    {.object = "glTFProperty", .property = "extras", .type = any},
    {.object = "glTFChildOfRootProperty", .property = "name", .type = string},

    {.object = "glTF", .property = "extensionsUsed", .type = array, .items = string, .min_items = 1, .unique_items = true, .severity = kWarn, .count_severity = kWarn},
    {.object = "glTF", .property = "extensionsRequired", .type = array, .items = string, .min_items = 1, .unique_items = true, .severity = kWarn, .count_severity = kWarn},
    {.object = "glTF", .property = "accessors", .type = array, .ref = "accessor", .items = object, .min_items = 1, .count_severity = kWarn},
    {.object = "glTF", .property = "animations", .type = array, .ref = "animation", .items = object, .min_items = 1, .count_severity = kWarn},
    {.object = "glTF", .property = "asset", .type = object, .required = true, .ref = "asset"},
    {.object = "glTF", .property = "buffers", .type = array, .ref = "buffer", .items = object, .min_items = 1, .count_severity = kWarn},
    {.object = "glTF", .property = "bufferViews", .type = array, .ref = "bufferView", .items = object, .min_items = 1, .count_severity = kWarn},
    {.object = "glTF", .property = "cameras", .type = array, .ref = "camera", .items = object, .min_items = 1, .count_severity = kWarn},
    {.object = "glTF", .property = "images", .type = array, .ref = "image", .items = object, .min_items = 1, .count_severity = kWarn},
    {.object = "glTF", .property = "materials", .type = array, .ref = "material", .items = object, .min_items = 1, .count_severity = kWarn},
    {.object = "glTF", .property = "meshes", .type = array, .ref = "mesh", .items = object, .min_items = 1, .count_severity = kWarn},
    {.object = "glTF", .property = "nodes", .type = array, .ref = "node", .items = object, .min_items = 1, .count_severity = kWarn},
    {.object = "glTF", .property = "samplers", .type = array, .ref = "sampler", .items = object, .min_items = 1, .count_severity = kWarn},
    {.object = "glTF", .property = "scene", .type = id},
    {.object = "glTF", .property = "scenes", .type = array, .ref = "scene", .items = object, .min_items = 1, .count_severity = kWarn},
    {.object = "glTF", .property = "skins", .type = array, .ref = "skin", .items = object, .min_items = 1, .count_severity = kWarn},
    {.object = "glTF", .property = "textures", .type = array, .ref = "texture", .items = object, .min_items = 1, .count_severity = kWarn},

    {.object = "accessor", .property = "bufferView", .type = id},
    {.object = "accessor", .property = "byteOffset", .type = integer, .minimum = 0, .limit = k53},
    {.object = "accessor", .property = "componentType", .type = integer, .required = true, .enumeration = "5120 5121 5122 5123 5125 5126"},
    {.object = "accessor", .property = "normalized", .type = boolean},
    {.object = "accessor", .property = "count", .type = integer, .required = true, .minimum = 1, .limit = k53},
    {.object = "accessor", .property = "type", .type = string, .required = true, .enumeration = "SCALAR VEC2 VEC3 VEC4 MAT2 MAT3 MAT4"},
    {.object = "accessor", .property = "max", .type = array, .items = number, .min_items = 1, .max_items = 16},
    {.object = "accessor", .property = "min", .type = array, .items = number, .min_items = 1, .max_items = 16},
    {.object = "accessor", .property = "sparse", .type = object, .ref = "accessor.sparse"},

    {.object = "accessor.sparse", .property = "count", .type = integer, .required = true, .minimum = 1, .limit = k53},
    {.object = "accessor.sparse", .property = "indices", .type = object, .required = true, .ref = "accessor.sparse.indices"},
    {.object = "accessor.sparse", .property = "values", .type = object, .required = true, .ref = "accessor.sparse.values"},

    {.object = "accessor.sparse.indices", .property = "bufferView", .type = id, .required = true},
    {.object = "accessor.sparse.indices", .property = "byteOffset", .type = integer, .minimum = 0, .limit = k53},
    {.object = "accessor.sparse.indices", .property = "componentType", .type = integer, .required = true, .enumeration = "5121 5123 5125"},

    {.object = "accessor.sparse.values", .property = "bufferView", .type = id, .required = true},
    {.object = "accessor.sparse.values", .property = "byteOffset", .type = integer, .minimum = 0, .limit = k53},

    {.object = "animation", .property = "channels", .type = array, .required = true, .ref = "animation.channel", .items = object, .min_items = 1},
    {.object = "animation", .property = "samplers", .type = array, .required = true, .ref = "animation.sampler", .items = object, .min_items = 1},

    {.object = "animation.channel", .property = "sampler", .type = id, .required = true},
    {.object = "animation.channel", .property = "target", .type = object, .required = true, .ref = "animation.channel.target"},

    {.object = "animation.channel.target", .property = "node", .type = id},
    {.object = "animation.channel.target", .property = "path", .type = string, .required = true, .enumeration = "translation rotation scale weights"},

    {.object = "animation.sampler", .property = "input", .type = id, .required = true},
    {.object = "animation.sampler", .property = "interpolation", .type = string, .enumeration = "LINEAR STEP CUBICSPLINE"},
    {.object = "animation.sampler", .property = "output", .type = id, .required = true},

    {.object = "asset", .property = "copyright", .type = string},
    {.object = "asset", .property = "generator", .type = string},
    {.object = "asset", .property = "version", .type = string, .required = true, .version_pattern = true},
    {.object = "asset", .property = "minVersion", .type = string, .version_pattern = true},

    {.object = "buffer", .property = "uri", .type = string},
    {.object = "buffer", .property = "byteLength", .type = integer, .required = true, .minimum = 1, .limit = k53},

    {.object = "bufferView", .property = "buffer", .type = id, .required = true},
    {.object = "bufferView", .property = "byteOffset", .type = integer, .minimum = 0, .limit = k53},
    {.object = "bufferView", .property = "byteLength", .type = integer, .required = true, .minimum = 1, .limit = k53},
    {.object = "bufferView", .property = "byteStride", .type = integer, .minimum = 4, .maximum = 252, .multiple_of = 4},
    {.object = "bufferView", .property = "target", .type = integer, .enumeration = "34962 34963"},

    {.object = "camera", .property = "orthographic", .type = object, .ref = "camera.orthographic"},
    {.object = "camera", .property = "perspective", .type = object, .ref = "camera.perspective"},
    {.object = "camera", .property = "type", .type = string, .required = true, .enumeration = "perspective orthographic"},

    {.object = "camera.orthographic", .property = "xmag", .type = number, .required = true},
    {.object = "camera.orthographic", .property = "ymag", .type = number, .required = true},
    {.object = "camera.orthographic", .property = "zfar", .type = number, .required = true, .exclusive_minimum = 0, .severity = kWarn},
    {.object = "camera.orthographic", .property = "znear", .type = number, .required = true, .minimum = 0, .severity = kWarn},

    {.object = "camera.perspective", .property = "aspectRatio", .type = number, .exclusive_minimum = 0, .severity = kWarn},
    {.object = "camera.perspective", .property = "yfov", .type = number, .required = true, .exclusive_minimum = 0, .severity = kWarn},
    {.object = "camera.perspective", .property = "zfar", .type = number, .exclusive_minimum = 0, .severity = kWarn},
    {.object = "camera.perspective", .property = "znear", .type = number, .required = true, .exclusive_minimum = 0, .severity = kWarn},

    {.object = "image", .property = "uri", .type = string},
    {.object = "image", .property = "mimeType", .type = string, .enumeration = "image/jpeg image/png"},
    {.object = "image", .property = "bufferView", .type = id},

    {.object = "material", .property = "pbrMetallicRoughness", .type = object, .ref = "material.pbrMetallicRoughness"},
    {.object = "material", .property = "normalTexture", .type = object, .ref = "material.normalTextureInfo"},
    {.object = "material", .property = "occlusionTexture", .type = object, .ref = "material.occlusionTextureInfo"},
    {.object = "material", .property = "emissiveTexture", .type = object, .ref = "textureInfo"},
    {.object = "material", .property = "emissiveFactor", .type = array, .items = number, .minimum = 0, .maximum = 1, .min_items = 3, .max_items = 3, .severity = kWarn},
    {.object = "material", .property = "alphaMode", .type = string, .enumeration = "OPAQUE MASK BLEND"},
    {.object = "material", .property = "alphaCutoff", .type = number, .minimum = 0, .severity = kWarn},
    {.object = "material", .property = "doubleSided", .type = boolean},

    {.object = "material.normalTextureInfo", .property = "scale", .type = number},

    {.object = "material.occlusionTextureInfo", .property = "strength", .type = number, .minimum = 0, .maximum = 1, .severity = kWarn},

    {.object = "material.pbrMetallicRoughness", .property = "baseColorFactor", .type = array, .items = number, .minimum = 0, .maximum = 1, .min_items = 4, .max_items = 4, .severity = kWarn},
    {.object = "material.pbrMetallicRoughness", .property = "baseColorTexture", .type = object, .ref = "textureInfo"},
    {.object = "material.pbrMetallicRoughness", .property = "metallicFactor", .type = number, .minimum = 0, .maximum = 1, .severity = kWarn},
    {.object = "material.pbrMetallicRoughness", .property = "roughnessFactor", .type = number, .minimum = 0, .maximum = 1, .severity = kWarn},
    {.object = "material.pbrMetallicRoughness", .property = "metallicRoughnessTexture", .type = object, .ref = "textureInfo"},

    {.object = "mesh", .property = "primitives", .type = array, .required = true, .ref = "mesh.primitive", .items = object, .min_items = 1},
    {.object = "mesh", .property = "weights", .type = array, .items = number, .min_items = 1, .count_severity = kWarn},

    {.object = "mesh.primitive", .property = "attributes", .type = id_map, .required = true, .min_items = 1, .count_severity = kWarn},
    {.object = "mesh.primitive", .property = "indices", .type = id},
    {.object = "mesh.primitive", .property = "material", .type = id},
    {.object = "mesh.primitive", .property = "mode", .type = integer, .enumeration = "0 1 2 3 4 5 6"},
    {.object = "mesh.primitive", .property = "targets", .type = array, .items = id_map, .min_items = 1, .count_severity = kWarn},

    {.object = "node", .property = "camera", .type = id},
    {.object = "node", .property = "children", .type = array, .items = id, .min_items = 1, .unique_items = true, .count_severity = kWarn},
    {.object = "node", .property = "skin", .type = id},
    {.object = "node", .property = "matrix", .type = array, .items = number, .min_items = 16, .max_items = 16},
    {.object = "node", .property = "mesh", .type = id},
    {.object = "node", .property = "rotation", .type = array, .items = number, .minimum = -1, .maximum = 1, .min_items = 4, .max_items = 4, .severity = kWarn},
    {.object = "node", .property = "scale", .type = array, .items = number, .min_items = 3, .max_items = 3},
    {.object = "node", .property = "translation", .type = array, .items = number, .min_items = 3, .max_items = 3},
    {.object = "node", .property = "weights", .type = array, .items = number, .min_items = 1, .count_severity = kWarn},

    {.object = "sampler", .property = "magFilter", .type = integer, .enumeration = "9728 9729"},
    {.object = "sampler", .property = "minFilter", .type = integer, .enumeration = "9728 9729 9984 9985 9986 9987"},
    {.object = "sampler", .property = "wrapS", .type = integer, .enumeration = "33071 33648 10497"},
    {.object = "sampler", .property = "wrapT", .type = integer, .enumeration = "33071 33648 10497"},

    {.object = "scene", .property = "nodes", .type = array, .items = id, .min_items = 1, .unique_items = true, .count_severity = kWarn},

    {.object = "skin", .property = "inverseBindMatrices", .type = id},
    {.object = "skin", .property = "skeleton", .type = id},
    {.object = "skin", .property = "joints", .type = array, .required = true, .items = id, .min_items = 1, .unique_items = true, .count_severity = kWarn},

    {.object = "texture", .property = "sampler", .type = id},
    {.object = "texture", .property = "source", .type = id},

    {.object = "textureInfo", .property = "index", .type = id, .required = true},
    {.object = "textureInfo", .property = "texCoord", .type = integer, .minimum = 0},

    {.object = "mesh.primitive.KHR_draco_mesh_compression", .property = "bufferView", .type = id, .required = true},
    {.object = "mesh.primitive.KHR_draco_mesh_compression", .property = "attributes", .type = id_map, .required = true, .min_items = 1},

    {.object = "node.EXT_mesh_gpu_instancing", .property = "attributes", .type = id_map, .required = true},
};

constexpr GltfObjectRule kObjectRules[] = {
    {"glTF", GltfObjectRuleKind::dependency, "scene", "scenes"},
    {"accessor", GltfObjectRuleKind::dependency, "byteOffset", "bufferView", kWarn},
    {"camera", GltfObjectRuleKind::not_both, "perspective", "orthographic"},
    {"camera", GltfObjectRuleKind::required_if, "perspective", "perspective"},
    {"camera", GltfObjectRuleKind::required_if, "orthographic", "orthographic"},
    {"image", GltfObjectRuleKind::exactly_one, "uri", "bufferView"},
    {"image", GltfObjectRuleKind::dependency, "bufferView", "mimeType", kWarn},
    {"material", GltfObjectRuleKind::dependency, "alphaCutoff", "alphaMode", kWarn},
    {"node", GltfObjectRuleKind::dependency, "weights", "mesh", kWarn},
    {"node", GltfObjectRuleKind::dependency, "skin", "mesh", kWarn},
    {"node", GltfObjectRuleKind::not_both, "matrix", "translation", kWarn},
    {"node", GltfObjectRuleKind::not_both, "matrix", "rotation", kWarn},
    {"node", GltfObjectRuleKind::not_both, "matrix", "scale", kWarn},
};
// clang-format on

}  // namespace

std::span<const GltfSchemaRule> gltf_schema_rules() noexcept {
  return kRules;
}
std::span<const GltfObjectRule> gltf_object_rules() noexcept {
  return kObjectRules;
}
std::span<const GltfSchemaObject> gltf_schema_objects() noexcept {
  return kObjects;
}

}  // namespace cullkit
