// Loader behaviour on small glTF documents built in memory: containers (data URI, GLB), index
// types, strips and fans, quantized positions, instancing, cameras, transforms, limits, and the
// validation errors with their JSON paths.
#include "gltf_test_builder.hpp"

#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/load_error.hpp>

#include <gtest/gtest.h>
#include <glm/gtc/quaternion.hpp>

#include <cmath>
#include <limits>
#include <string>

namespace {

using cullkit::test::GltfBuilder;
using nlohmann::json;

cullkit::Scene load_text(const std::string& text, const cullkit::GltfLoadOptions& options = {}) {
  return cullkit::load_gltf_from_memory(text.data(), text.size(), "", "mem.gltf", options);
}

/// Expects a LoadError whose JSON path contains `path_part`; returns the message.
std::string expect_error(const std::string& text, const std::string& path_part,
                         const cullkit::GltfLoadOptions& options = {}) {
  try {
    (void)load_text(text, options);
  } catch (const cullkit::LoadError& e) {
    EXPECT_EQ(e.file(), "mem.gltf");
    EXPECT_NE(e.json_path().find(path_part), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("mem.gltf: ", 0), 0u) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "loaded; expected an error at " << path_part;
  return {};
}

bool has_warning(const cullkit::Scene& s, const std::string& part) {
  for (const auto& w : s.warnings) {
    if (w.find(part) != std::string::npos) return true;
  }
  return false;
}

/// A unit right triangle in z = 0, counter-clockwise seen from +z, on one translated node.
GltfBuilder triangle_scene(int index_component_type = 5123) {
  GltfBuilder b;
  const int pos = b.add_positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
  int idx = -1;
  if (index_component_type == 5121)
    idx = b.add_accessor(std::vector<std::uint8_t>{0, 1, 2}, 5121, "SCALAR", 3);
  if (index_component_type == 5123)
    idx = b.add_accessor(std::vector<std::uint16_t>{0, 1, 2}, 5123, "SCALAR", 3);
  if (index_component_type == 5125)
    idx = b.add_accessor(std::vector<std::uint32_t>{0, 1, 2}, 5125, "SCALAR", 3);
  b.add_mesh(pos, idx);
  b.add_node({{"mesh", 0}, {"translation", {10, 0, 0}}, {"name", "tri"}});
  b.set_scene({0});
  return b;
}

TEST(GltfMemory, DataUriTriangleWithEveryIndexType) {
  for (const int type : {5121, 5123, 5125, 0}) {
    const cullkit::Scene s = load_text(triangle_scene(type).gltf());
    ASSERT_EQ(s.meshes.size(), 1u);
    ASSERT_EQ(s.meshes[0].primitives.size(), 1u);
    const auto& p = s.meshes[0].primitives[0];
    EXPECT_EQ(p.indices, (std::vector<std::uint32_t>{0, 1, 2})) << type;
    EXPECT_EQ(p.positions[1], glm::vec3(1, 0, 0));
    ASSERT_EQ(s.graph.size(), 1u);
    EXPECT_EQ(s.graph.name(0), "tri");
    EXPECT_EQ(s.graph.world(0)[3], glm::vec4(10, 0, 0, 1));
    const auto& box = s.graph.subtree_bounds(0).aabb;
    // World bounds are rounded outward by ~1e-6 relative (see transform(Aabb, mat4)).
    EXPECT_LE(box.min.x, 10.0f);
    EXPECT_NEAR(box.min.x, 10.0f, 1e-4f);
    EXPECT_GE(box.max.x, 11.0f);
    EXPECT_NEAR(box.max.x, 11.0f, 1e-4f);
    EXPECT_TRUE(s.warnings.empty()) << s.warnings.front();
  }
}

TEST(GltfMemory, GlbMatchesGltf) {
  const GltfBuilder b = triangle_scene();
  const std::vector<unsigned char> glb = b.glb();
  const cullkit::Scene s = cullkit::load_gltf_from_memory(glb.data(), glb.size(), "", "mem.glb");
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].primitives[0].positions, load_text(b.gltf()).meshes[0].primitives[0].positions);
  EXPECT_TRUE(s.warnings.empty());

  std::vector<unsigned char> truncated(glb.begin(), glb.end() - 4);
  EXPECT_THROW((void)cullkit::load_gltf_from_memory(truncated.data(), truncated.size(), "", "t.glb"),
               cullkit::LoadError);
  std::vector<unsigned char> trailing = glb;
  trailing.insert(trailing.end(), {1, 2, 3});
  const cullkit::Scene t = cullkit::load_gltf_from_memory(trailing.data(), trailing.size(), "", "x.glb");
  EXPECT_TRUE(has_warning(t, "extra bytes"));
}

/// Signed doubled area's z of every triangle (all must face +z after conversion).
void expect_all_face_plus_z(const cullkit::Primitive& p) {
  for (std::size_t t = 0; t < p.triangle_count(); ++t) {
    const glm::vec3 a = p.positions[p.indices[3 * t]];
    const glm::vec3 b = p.positions[p.indices[3 * t + 1]];
    const glm::vec3 c = p.positions[p.indices[3 * t + 2]];
    EXPECT_GT(glm::cross(b - a, c - a).z, 0.0f) << "triangle " << t;
  }
}

TEST(GltfMemory, StripsAndFansBecomeListsWithTheirWinding) {
  GltfBuilder b;
  // Strip over a 2x1 quad row: 0(0,0) 1(0,1) 2(1,0) 3(1,1) 4(2,0) 5(2,1) -> 4 triangles.
  const int strip_pos = b.add_positions({0, 0, 0, 0, 1, 0, 1, 0, 0, 1, 1, 0, 2, 0, 0, 2, 1, 0});
  // Strip winding: glTF's first triangle (0,1,2) must be CCW, so order the strip as 1,0,3,2,5,4.
  const int strip_idx = b.add_accessor(std::vector<std::uint16_t>{1, 0, 3, 2, 5, 4}, 5123, "SCALAR", 6);
  b.add_mesh(strip_pos, strip_idx, 5);
  // Fan around the origin: 5 vertices -> 3 triangles, counter-clockwise.
  const int fan_pos = b.add_positions({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, -1, 1, 0});
  b.add_mesh(fan_pos, -1, 6);
  b.add_node({{"mesh", 0}});
  b.add_node({{"mesh", 1}});
  b.set_scene({0, 1});
  const cullkit::Scene s = load_text(b.gltf());
  ASSERT_EQ(s.meshes.size(), 2u);
  EXPECT_EQ(s.meshes[0].triangle_count(), 4u);
  EXPECT_EQ(s.meshes[1].triangle_count(), 3u);
  expect_all_face_plus_z(s.meshes[0].primitives[0]);
  expect_all_face_plus_z(s.meshes[1].primitives[0]);
}

TEST(GltfMemory, PointsAndLinesAreSkippedWithAWarning) {
  GltfBuilder b;
  const int pos = b.add_positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
  b.doc["meshes"].push_back({{"primitives",
                              {{{"attributes", {{"POSITION", pos}}}, {"mode", 0}},
                               {{"attributes", {{"POSITION", pos}}}, {"mode", 1}},
                               {{"attributes", {{"POSITION", pos}}}, {"mode", 4}}}}});
  b.add_node({{"mesh", 0}});
  b.set_scene({0});
  const cullkit::Scene s = load_text(b.gltf());
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].primitives.size(), 1u);
  EXPECT_TRUE(has_warning(s, "2 POINTS/LINES")) << (s.warnings.empty() ? "" : s.warnings[0]);
}

TEST(GltfMemory, QuantizedPositions) {
  GltfBuilder b;
  b.doc["extensionsUsed"] = {"KHR_mesh_quantization"};
  b.doc["extensionsRequired"] = {"KHR_mesh_quantization"};
  // Normalized SHORT (padded to 4-byte elements with a stride of 8) and plain UNSIGNED_BYTE.
  const std::vector<std::int16_t> shorts{0, 0, 0, 0, 32767, 0, 0, 0, 0, -32767, 16384, 0};
  const int view = b.add_view(shorts.data(), shorts.size() * 2, 8);
  b.doc["accessors"].push_back(
      {{"bufferView", view}, {"componentType", 5122}, {"type", "VEC3"}, {"count", 3}, {"normalized", true}});
  const int norm = static_cast<int>(b.doc["accessors"].size() - 1);
  b.add_mesh(norm, -1);
  const std::vector<std::uint8_t> bytes{0, 0, 0, 0, 200, 0, 0, 0, 0, 0, 7, 0};
  const int view2 = b.add_view(bytes.data(), bytes.size(), 4);
  b.doc["accessors"].push_back(
      {{"bufferView", view2}, {"componentType", 5121}, {"type", "VEC3"}, {"count", 3}});
  b.add_mesh(static_cast<int>(b.doc["accessors"].size() - 1), -1);
  b.add_node({{"mesh", 0}});
  b.add_node({{"mesh", 1}});
  b.set_scene({0, 1});
  const cullkit::Scene s = load_text(b.gltf());
  const auto& p = s.meshes[0].primitives[0].positions;
  EXPECT_FLOAT_EQ(p[1].x, 1.0f);
  EXPECT_FLOAT_EQ(p[2].y, -1.0f);
  EXPECT_NEAR(p[2].z, 16384.0f / 32767.0f, 1e-6f);
  const auto& q = s.meshes[1].primitives[0].positions;
  EXPECT_FLOAT_EQ(q[1].x, 200.0f);
  EXPECT_FLOAT_EQ(q[2].z, 7.0f);
}

TEST(GltfMemory, GpuInstancingExpandsIntoChildNodes) {
  GltfBuilder b = triangle_scene();
  const int t = b.add_accessor(std::vector<float>{0, 0, 0, 5, 0, 0, 0, 5, 0}, 5126, "VEC3", 3);
  const int s_ = b.add_accessor(std::vector<float>{1, 1, 1, 2, 2, 2, 1, 1, 1}, 5126, "VEC3", 3);
  b.doc["extensionsUsed"] = {"EXT_mesh_gpu_instancing"};
  b.doc["nodes"][0]["extensions"] = {
      {"EXT_mesh_gpu_instancing", {{"attributes", {{"TRANSLATION", t}, {"SCALE", s_}}}}}};
  const cullkit::Scene s = load_text(b.gltf());
  ASSERT_EQ(s.graph.size(), 4u);
  const auto instances = s.mesh_instances();
  ASSERT_EQ(instances.size(), 3u);
  EXPECT_EQ(s.graph.mesh(0), cullkit::no_mesh);
  for (const auto n : instances) EXPECT_EQ(s.graph.parent(n), 0u);
  // Instance 1: world = node translation (10,0,0) * instance T (5,0,0) * S 2.
  EXPECT_EQ(s.graph.world(instances[1])[3], glm::vec4(15, 0, 0, 1));
  EXPECT_FLOAT_EQ(s.graph.world(instances[1])[0][0], 2.0f);

  cullkit::GltfLoadOptions small;
  small.max_nodes = 3;
  expect_error(b.gltf(), "EXT_mesh_gpu_instancing", small);
}

TEST(GltfMemory, MaterialFlagsAndCameras) {
  GltfBuilder b = triangle_scene();
  b.doc["materials"] = {
      {{"doubleSided", true}, {"pbrMetallicRoughness", {{"baseColorFactor", {1, 0, 0, 0.5}}}}}};
  b.doc["meshes"][0]["primitives"][0]["material"] = 0;
  b.doc["cameras"] = {
      {{"type", "perspective"}, {"perspective", {{"yfov", 0.5}, {"znear", 0.25}}}},
      {{"type", "perspective"}, {"perspective", {{"yfov", 0.5}, {"znear", 2.0}, {"zfar", 1.0}}}}};
  b.add_node({{"camera", 0}, {"translation", {0, 0, 5}}});
  b.add_node({{"camera", 1}});
  b.set_scene({0, 1, 2});
  const cullkit::Scene s = load_text(b.gltf());
  const auto& p = s.meshes[0].primitives[0];
  EXPECT_TRUE(p.double_sided);
  EXPECT_FALSE(p.backface_safe);
  EXPECT_EQ(p.base_color, glm::vec4(1, 0, 0, 0.5f));
  ASSERT_EQ(s.cameras.size(), 2u);
  EXPECT_FLOAT_EQ(s.cameras[0].yfov, 0.5f);
  EXPECT_FLOAT_EQ(s.cameras[0].znear, 0.25f);
  EXPECT_TRUE(std::isinf(s.cameras[0].zfar));
  EXPECT_EQ(s.graph.world(s.cameras[0].node)[3], glm::vec4(0, 0, 5, 1));
  EXPECT_TRUE(std::isinf(s.cameras[1].zfar)) << "zfar <= znear must be sanitised";
  EXPECT_TRUE(has_warning(s, "zfar"));
}

TEST(GltfMemory, TransformsAreSanitisedOrRefused) {
  GltfBuilder b = triangle_scene();
  b.doc["nodes"][0]["rotation"] = {0, 0, 2, 0};  // 180 degrees about z, length 2
  const cullkit::Scene s = load_text(b.gltf());
  EXPECT_TRUE(has_warning(s, "non-unit quaternion"));
  const glm::quat r = s.graph.local(0).rotation;
  EXPECT_NEAR(glm::length(r), 1.0f, 1e-6f);
  EXPECT_NEAR(std::abs(r.z), 1.0f, 1e-6f);

  b.doc["nodes"][0]["rotation"] = {0, 0, 0, 1};
  b.doc["nodes"][0]["translation"] = {1e39, 0, 0};  // finite in JSON, infinite as float
  expect_error(b.gltf(), "nodes[0].translation");
  b.doc["nodes"][0].erase("translation");
  b.doc["nodes"][0]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1e39, 0, 0, 1};
  expect_error(b.gltf(), "nodes[0].matrix");
}

TEST(GltfMemory, ReferencesAndHierarchyAreValidated) {
  GltfBuilder b = triangle_scene();
  b.doc["meshes"][0]["primitives"][0]["indices"] = 7;
  expect_error(b.gltf(), "meshes[0].primitives[0].indices");

  b = triangle_scene();
  b.add_node({{"children", {2}}});
  b.add_node({{"children", {1}}});
  expect_error(b.gltf(), "nodes[");  // cycle 1 -> 2 -> 1

  b = triangle_scene();
  b.add_node({{"children", {0}}});
  b.add_node({{"children", {0}}});
  expect_error(b.gltf(), "nodes[2].children[0]");  // node 0 has two parents

  b = triangle_scene();
  b.add_node({{"children", {0}}});
  b.set_scene({0, 1});
  expect_error(b.gltf(), "scenes[0].nodes[0]");  // a scene root that is a child

  b = triangle_scene();
  b.doc["nodes"][0]["mesh"] = 3;
  expect_error(b.gltf(), "nodes[0].mesh");
  b = triangle_scene();
  b.doc["scene"] = 4;
  expect_error(b.gltf(), "scene");
  b = triangle_scene();
  b.doc["nodes"][0]["camera"] = 0;
  expect_error(b.gltf(), "nodes[0].camera");
}

TEST(GltfMemory, IndexAndRangeErrors) {
  GltfBuilder b;
  const int pos = b.add_positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
  const int idx = b.add_accessor(std::vector<std::uint16_t>{0, 1, 3}, 5123, "SCALAR", 3);
  b.add_mesh(pos, idx);
  b.add_node({{"mesh", 0}});
  b.set_scene({0});
  const std::string msg = expect_error(b.gltf(), "meshes[0].primitives[0].indices");
  EXPECT_NE(msg.find("vertex count 3"), std::string::npos) << msg;

  // A declared count far beyond the data is refused before anything is allocated.
  b.doc["accessors"][0]["count"] = 2000000000;
  expect_error(b.gltf(), "accessors[0]");
  b.doc["accessors"][0]["count"] = 3;

  b.doc["bufferViews"][0]["byteLength"] = 1u << 30;
  expect_error(b.gltf(), "bufferViews[0]");
  b.doc["bufferViews"][0]["byteLength"] = 36;

  b.doc["bufferViews"][0]["byteStride"] = 8;  // smaller than a VEC3 of floats
  expect_error(b.gltf(), "accessors[0]");
  b.doc["bufferViews"][0].erase("byteStride");

  // INT is not a glTF 2.0 component type: an unused accessor so typed is a warning, a used one
  // is refused where it is used.
  b.doc["accessors"][0]["componentType"] = 5124;
  const std::string unknown = expect_error(b.gltf(), "meshes[0].primitives[0].attributes.POSITION");
  EXPECT_NE(unknown.find("componentType 5124"), std::string::npos) << unknown;
  b.doc["accessors"][0]["componentType"] = 5126;

  b.doc["accessors"][0]["bufferView"] = "zero";
  expect_error(b.gltf(), "accessors[0].bufferView");
}

TEST(GltfMemory, NonFinitePositionsAreRefused) {
  GltfBuilder b;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const int pos = b.add_accessor(std::vector<float>{0, 0, 0, nan, 0, 0, 0, 1, 0}, 5126, "VEC3", 3);
  b.add_mesh(pos, -1);
  b.add_node({{"mesh", 0}});
  b.set_scene({0});
  const std::string msg = expect_error(b.gltf(), "meshes[0].primitives[0].attributes.POSITION");
  EXPECT_NE(msg.find("vertex 1"), std::string::npos) << msg;
}

TEST(GltfMemory, SpecAllowancesTinygltfRefuses) {
  // Index accessor without a bufferView (all zeros) and a buffer without uri nobody reads.
  GltfBuilder b = triangle_scene();
  b.doc["accessors"].push_back({{"componentType", 5123}, {"type", "SCALAR"}, {"count", 3}});
  b.doc["meshes"][0]["primitives"][0]["indices"] = static_cast<int>(b.doc["accessors"].size() - 1);
  json doc = json::parse(b.gltf());
  doc["buffers"].push_back({{"byteLength", 64}});
  const cullkit::Scene s = load_text(doc.dump());
  EXPECT_EQ(s.meshes[0].primitives[0].indices, (std::vector<std::uint32_t>{0, 0, 0}));

  // Reading a buffer without data is an error naming it.
  doc["bufferViews"].push_back({{"buffer", 1}, {"byteLength", 36}});
  doc["accessors"].push_back({{"bufferView", static_cast<int>(doc["bufferViews"].size() - 1)},
                              {"componentType", 5126},
                              {"type", "VEC3"},
                              {"count", 3}});
  doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = static_cast<int>(doc["accessors"].size() - 1);
  const std::string msg = expect_error(doc.dump(), "POSITION");
  EXPECT_NE(msg.find("buffers[1]"), std::string::npos) << msg;
}

TEST(GltfMemory, RequiredExtensions) {
  GltfBuilder b = triangle_scene();
  // The compression extensions are decoded (test_gltf_compressed*.cpp): required, they load.
  for (const char* supported :
       {"KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_mesh_quantization"}) {
    b.doc["extensionsUsed"] = {supported};
    b.doc["extensionsRequired"] = {supported};
    EXPECT_FALSE(has_warning(load_text(b.gltf()), supported)) << supported;
  }
  // KHR_meshopt_compression (a different bitstream revision) changes geometry and is refused.
  b.doc["extensionsUsed"] = {"KHR_meshopt_compression"};
  b.doc["extensionsRequired"] = {"KHR_meshopt_compression"};
  expect_error(b.gltf(), "extensionsRequired[0]");
  b.doc["extensionsUsed"] = {"KHR_texture_basisu"};
  b.doc["extensionsRequired"] = {"KHR_texture_basisu"};
  EXPECT_TRUE(has_warning(load_text(b.gltf()), "KHR_texture_basisu"));
}

TEST(GltfMemory, OnlyTheChosenSceneIsInstanced) {
  GltfBuilder b = triangle_scene();
  b.add_node({{"mesh", 0}});
  b.add_node({{"mesh", 0}, {"children", {1}}});
  b.doc["scenes"].push_back({{"nodes", {2}}});
  EXPECT_EQ(load_text(b.gltf()).graph.size(), 1u);
  cullkit::GltfLoadOptions second;
  second.scene = 1;
  const cullkit::Scene s = load_text(b.gltf(), second);
  ASSERT_EQ(s.graph.size(), 2u);
  EXPECT_EQ(s.graph.parent(1), 0u);
  second.scene = 5;
  expect_error(b.gltf(), "scenes", second);
}

TEST(GltfMemory, HostileInputsFailCleanly) {
  EXPECT_THROW((void)load_text(""), cullkit::LoadError);
  EXPECT_THROW((void)load_text("[]"), cullkit::LoadError);
  EXPECT_THROW((void)load_text("{\"asset\":{\"version\":\"1.0\"}}"), cullkit::LoadError);
  EXPECT_THROW((void)load_text("\xEF\xBB\xBF{\"asset\":{\"version\":\"2.0\"}}"), cullkit::LoadError);
  std::string deep = "{\"asset\":{\"version\":\"2.0\"},\"extras\":";
  deep += std::string(100000, '[') + std::string(100000, ']') + "}";
  expect_error(deep, "");
  cullkit::GltfLoadOptions tiny;
  tiny.max_file_bytes = 16;
  EXPECT_THROW((void)load_text(triangle_scene().gltf(), tiny), cullkit::LoadError);
  tiny = {};
  tiny.max_triangles = 0;
  expect_error(triangle_scene().gltf(), "meshes[0]", tiny);
  // The minimal valid document is an empty scene.
  const cullkit::Scene empty = load_text("{\"asset\":{\"version\":\"2.0\"}}");
  EXPECT_EQ(empty.graph.size(), 0u);
}

TEST(GltfMemory, MissingFileAndTexture) {
  EXPECT_THROW((void)cullkit::load_gltf("/nonexistent/x.gltf"), cullkit::LoadError);
  GltfBuilder b = triangle_scene();
  b.doc["images"] = {{{"uri", "does_not_exist.png"}}};
  b.doc["textures"] = {{{"source", 0}}};
  b.doc["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
  const std::string text = b.gltf();
  const cullkit::Scene s = cullkit::load_gltf_from_memory(text.data(), text.size(), "/nonexistent", "m.gltf");
  EXPECT_EQ(s.meshes[0].triangle_count(), 1u);
  EXPECT_FALSE(s.warnings.empty());
  b.doc["images"] = {{{"uri", "data:image/png;base64,AAAA"}}};  // decodes to bytes that are no PNG
  EXPECT_TRUE(has_warning(load_text(b.gltf()), "images[0]"));
}

}  // namespace
