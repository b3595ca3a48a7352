// `cullkit gen`: generated scenes written as glTF and read back by the loader unchanged.
#include "cli_util.hpp"

#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/scene_generators.hpp>

#include <gtest/gtest.h>

#include <map>

#include <nlohmann/json.hpp>

namespace {

using cullkit::test::one_line_error;
using cullkit::test::run_cli;
using cullkit::test::TempDir;

void expect_same_scene(const cullkit::Scene& a, const cullkit::Scene& b) {
  const cullkit::SceneStats sa = cullkit::compute_stats(a);
  const cullkit::SceneStats sb = cullkit::compute_stats(b);
  EXPECT_EQ(sa.mesh_nodes, sb.mesh_nodes);
  EXPECT_EQ(sa.meshes, sb.meshes);
  EXPECT_EQ(sa.primitives, sb.primitives);
  EXPECT_EQ(sa.vertices, sb.vertices);
  EXPECT_EQ(sa.mesh_triangles, sb.mesh_triangles);
  EXPECT_EQ(sa.scene_triangles, sb.scene_triangles);
  EXPECT_EQ(sa.closed_meshes, sb.closed_meshes);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(sa.bounds.min[k], sb.bounds.min[k], 1e-3f);
    EXPECT_NEAR(sa.bounds.max[k], sb.bounds.max[k], 1e-3f);
  }
  // Same world placement of every instance, in node order.
  const auto ia = a.mesh_instances();
  const auto ib = b.mesh_instances();
  ASSERT_EQ(ia.size(), ib.size());
  for (std::size_t i = 0; i < ia.size(); i += std::max<std::size_t>(1, ia.size() / 97)) {
    const auto& ba = a.graph.own_bounds(ia[i]).aabb;
    const auto& bb = b.graph.own_bounds(ib[i]).aabb;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(ba.min[k], bb.min[k], 1e-3f) << "instance " << i;
      EXPECT_NEAR(ba.max[k], bb.max[k], 1e-3f) << "instance " << i;
    }
  }
  // Cells and portals: same names, regions, members and polygons.
  ASSERT_EQ(a.cells.size(), b.cells.size());
  std::map<std::string, std::size_t> by_name;
  for (std::size_t c = 0; c < b.cells.size(); ++c) by_name[b.cells[c].name] = c;
  std::vector<std::size_t> remap(a.cells.size());
  for (std::size_t c = 0; c < a.cells.size(); ++c) {
    const std::string name = a.cells[c].name.empty() ? "cell_" + std::to_string(c) : a.cells[c].name;
    ASSERT_TRUE(by_name.count(name)) << "cell " << name << " missing after the round trip";
    const auto& cb = b.cells[by_name[name]];
    remap[c] = by_name[name];
    EXPECT_EQ(a.cells[c].nodes.size(), cb.nodes.size()) << name;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(a.cells[c].bounds.min[k], cb.bounds.min[k], 1e-4f) << name;
      EXPECT_NEAR(a.cells[c].bounds.max[k], cb.bounds.max[k], 1e-4f) << name;
    }
  }
  ASSERT_EQ(a.portals.size(), b.portals.size());
  for (std::size_t p = 0; p < a.portals.size(); ++p) {
    const auto& pa = a.portals[p];
    const auto& pb = b.portals[p];
    EXPECT_EQ(remap[pa.cells[0]], pb.cells[0]) << "portal " << p;
    EXPECT_EQ(remap[pa.cells[1]], pb.cells[1]) << "portal " << p;
    ASSERT_EQ(pa.polygon.size(), pb.polygon.size());
    for (std::size_t v = 0; v < pa.polygon.size(); ++v) {
      EXPECT_LT(glm::length(pa.polygon[v] - pb.polygon[v]), 1e-4f) << "portal " << p;
    }
  }
}

TEST(CliGen, CityRoundTripsThroughGlb) {
  TempDir dir("gen");
  const std::string out = dir.file("city.glb");
  const auto r = run_cli("gen city:n=300,seed=4 --out '" + out + "'", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote"), std::string::npos);
  const cullkit::Scene original = cullkit::generate_scene("city:n=300,seed=4");
  const cullkit::Scene loaded = cullkit::load_gltf(out);
  expect_same_scene(original, loaded);
}

TEST(CliGen, RoomsKeepCellsAndPortals) {
  TempDir dir("gen");
  for (const char* ext : {".glb", ".gltf"}) {
    const std::string out = dir.file(std::string("rooms") + ext);
    const auto r = run_cli("gen rooms:n=400,seed=2 --out '" + out + "' --json", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    const cullkit::Scene original = cullkit::generate_scene("rooms:n=400,seed=2");
    EXPECT_EQ(j.at("cells").get<std::size_t>(), original.cells.size());
    EXPECT_EQ(j.at("portals").get<std::size_t>(), original.portals.size());
    ASSERT_GT(original.cells.size(), 1u);
    ASSERT_GT(original.portals.size(), 0u);
    const cullkit::Scene loaded = cullkit::load_gltf(out);
    expect_same_scene(original, loaded);
  }
}

TEST(CliGen, ScatterAndGenPrefix) {
  TempDir dir("gen");
  const std::string out = dir.file("s.glb");
  const auto r = run_cli("gen gen:scatter:n=200,clustered=1 --out '" + out + "'", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  expect_same_scene(cullkit::generate_scene("scatter:n=200,clustered=1"), cullkit::load_gltf(out));
}

TEST(CliGen, BadInputAndUsage) {
  TempDir dir("gen");
  auto r = run_cli("gen nosuch:n=5 --out '" + dir.file("x.glb") + "'", dir);
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(one_line_error(r.err)) << r.err;
  r = run_cli("gen city:n=0 --out '" + dir.file("x.glb") + "'", dir);
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(one_line_error(r.err)) << r.err;
  r = run_cli("gen city:n=10 --out '" + dir.file("x.obj") + "'", dir);
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(one_line_error(r.err)) << r.err;
  r = run_cli("gen city:n=10 --out '" + dir.file("missing-dir/x.glb") + "'", dir);
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(one_line_error(r.err)) << r.err;
  r = run_cli("gen city:n=10", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(one_line_error(r.err)) << r.err;
  r = run_cli("gen --out x.glb", dir);
  EXPECT_EQ(r.code, 2);
}

}  // namespace
