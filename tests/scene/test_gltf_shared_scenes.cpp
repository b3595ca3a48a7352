// Every scene in ../shared/scenes loads and matches the counts of its manifest.json entry.
// The manifest counts every node of the file (all are reachable from the default scene in this
// set), mesh_nodes = nodes referencing a mesh, triangles_unique = over the meshes array,
// triangles_instanced = over the mesh nodes.
#include "test_data.hpp"

#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/load_error.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

namespace {

using nlohmann::json;

std::vector<json> manifest_entries() {
  std::vector<json> entries;
  const auto dir = cullkit::test::shared_data_dir();
  if (dir) {
    std::ifstream in(*dir / "scenes" / "manifest.json");
    if (in) {
      for (auto& e : json::parse(in)) entries.push_back(e);
    }
  }
  if (entries.empty()) entries.push_back(json{{"name", "shared_data_absent"}});
  return entries;
}

class SharedScene : public ::testing::TestWithParam<json> {};

TEST_P(SharedScene, LoadsWithManifestCounts) {
  CULLKIT_REQUIRE_SHARED_DATA(shared);
  const json& e = GetParam();
  ASSERT_TRUE(e.contains("main")) << "manifest.json missing";
  const auto file = shared / "scenes" / e["name"].get<std::string>() / e["main"].get<std::string>();
  cullkit::Scene scene;
  try {
    scene = cullkit::load_gltf(file);
  } catch (const cullkit::LoadError& err) {
    FAIL() << err.what();
  }
  std::size_t primitives = 0;
  std::size_t unique = 0;
  for (const auto& m : scene.meshes) {
    primitives += m.primitives.size();
    unique += m.triangle_count();
  }
  const std::vector<cullkit::NodeId> instances = scene.mesh_instances();
  std::size_t instanced = 0;
  for (const cullkit::NodeId n : instances) {
    instanced += scene.meshes[static_cast<std::size_t>(scene.graph.mesh(n))].triangle_count();
  }
  // The file's own nodes and meshes: skinned and morphed instances add root nodes and mesh copies
  // (docs/animation.md) that compute_stats() leaves out.
  const cullkit::SceneStats stats = cullkit::compute_stats(scene);
  EXPECT_EQ(stats.nodes, e["nodes"].get<std::size_t>());
  EXPECT_EQ(instances.size(), e["mesh_nodes"].get<std::size_t>());
  EXPECT_EQ(stats.meshes, e["meshes"].get<std::size_t>());
  EXPECT_EQ(stats.primitives, e["primitives"].get<std::size_t>());
  EXPECT_EQ(stats.mesh_triangles, e["triangles_unique"].get<std::size_t>());
  EXPECT_EQ(scene.animation.deformed.empty() ? primitives : stats.primitives, stats.primitives);
  EXPECT_EQ(scene.animation.deformed.empty() ? unique : stats.mesh_triangles, stats.mesh_triangles);
  EXPECT_EQ(instanced, e["triangles_instanced"].get<std::size_t>());
  EXPECT_EQ(scene.cameras.size() > 0, e["cameras"].get<int>() > 0);

  // Parents precede children, every index is in range, and the world boxes are finite.
  for (cullkit::NodeId n = 0; n < scene.graph.size(); ++n) {
    const cullkit::NodeId p = scene.graph.parent(n);
    EXPECT_TRUE(p == cullkit::invalid_node || p < n) << "node " << n;
    const auto mesh = scene.graph.mesh(n);
    EXPECT_TRUE(mesh == cullkit::no_mesh || static_cast<std::size_t>(mesh) < scene.meshes.size());
  }
  for (const auto& m : scene.meshes) {
    for (const auto& prim : m.primitives) {
      EXPECT_EQ(prim.indices.size() % 3, 0u);
      EXPECT_TRUE(prim.normals.empty() || prim.normals.size() == prim.positions.size());
      for (const std::uint32_t i : prim.indices) ASSERT_LT(i, prim.positions.size());
      for (const auto& p : prim.positions)
        ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
    }
  }
}

std::string scene_name(const ::testing::TestParamInfo<json>& info) {
  return info.param["name"].get<std::string>();
}

INSTANTIATE_TEST_SUITE_P(Manifest, SharedScene, ::testing::ValuesIn(manifest_entries()), scene_name);

}  // namespace
