// cullkit cells and portals from node extras (docs/portals.md): cell membership by subtree,
// explicit and derived cell boxes, portals from an explicit polygon or from a planar mesh, and
// errors for malformed conventions.
#include "gltf_test_builder.hpp"

#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/load_error.hpp>

#include <gtest/gtest.h>

#include <string>

namespace {

using cullkit::test::GltfBuilder;

cullkit::Scene load(const GltfBuilder& b) {
  const std::string text = b.gltf();
  return cullkit::load_gltf_from_memory(text.data(), text.size(), "", "rooms.gltf");
}

/// Two rooms side by side along x: room "a" around x in [0,1], room "b" at x in [4,5]; a
/// doorway quad in the plane x = 2.5 between them.
GltfBuilder two_rooms() {
  GltfBuilder b;
  const int pos = b.add_positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
  b.add_mesh(pos, -1);
  const int quad = b.add_positions({0, 0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1});
  b.add_mesh(quad, -1);
  b.add_node({{"mesh", 0}});                                             // 0: furniture of a
  b.add_node({{"mesh", 0}, {"translation", {4, 0, 0}}});                 // 1: furniture of b
  b.add_node({{"children", {0}}, {"extras", {{"cullkit_cell", "a"}}}});  // 2
  b.add_node({{"children", {1}},
              {"extras",
               {{"cullkit_cell", "b"}, {"cullkit_cell_min", {3, -1, -1}}, {"cullkit_cell_max", {6, 2, 2}}}}});
  b.add_node({{"extras",
               {{"cullkit_portal", {"a", "b"}},
                {"cullkit_portal_quad", {{2.5, 0, 0}, {2.5, 1, 0}, {2.5, 1, 1}, {2.5, 0, 1}}}}}});      // 4
  b.add_node({{"mesh", 1}, {"translation", {3, 0, 0}}, {"extras", {{"cullkit_portal", {"b", "a"}}}}});  // 5
  b.set_scene({2, 3, 4, 5});
  return b;
}

TEST(GltfExtras, CellsAndPortals) {
  const cullkit::Scene s = load(two_rooms());
  ASSERT_EQ(s.cells.size(), 2u);
  EXPECT_EQ(s.cells[0].name, "a");
  EXPECT_EQ(s.cells[1].name, "b");
  ASSERT_EQ(s.cells[0].nodes.size(), 1u);
  EXPECT_EQ(s.graph.mesh(s.cells[0].nodes[0]), 0);
  // Cell a's box is its subtree's bounds; cell b's is the explicit box.
  // (Bounds are rounded outward by ~1e-6 relative, hence NEAR.)
  EXPECT_NEAR(s.cells[0].bounds.max.x, 1.0f, 1e-5f);
  EXPECT_NEAR(s.cells[1].bounds.min.x, 3.0f, 1e-5f);
  EXPECT_NEAR(s.cells[1].bounds.max.x, 6.0f, 1e-5f);

  ASSERT_EQ(s.portals.size(), 2u);
  EXPECT_EQ(s.portals[0].cells[0], 0u);
  EXPECT_EQ(s.portals[0].cells[1], 1u);
  ASSERT_EQ(s.portals[0].polygon.size(), 4u);
  for (const auto& p : s.portals[0].polygon) EXPECT_FLOAT_EQ(p.x, 2.5f);
  // The mesh portal becomes the hull of its quad in world space and is not instanced.
  ASSERT_EQ(s.portals[1].polygon.size(), 4u);
  for (const auto& p : s.portals[1].polygon) EXPECT_FLOAT_EQ(p.x, 3.0f);
  EXPECT_EQ(s.mesh_instances().size(), 2u);
}

TEST(GltfExtras, MalformedConventionsAreErrors) {
  const auto expect_path = [](const GltfBuilder& b, const std::string& part) {
    try {
      (void)load(b);
      ADD_FAILURE() << "loaded";
    } catch (const cullkit::LoadError& e) {
      EXPECT_NE(e.json_path().find(part), std::string::npos) << e.what();
    }
  };
  GltfBuilder b = two_rooms();
  b.doc["nodes"][4]["extras"]["cullkit_portal"] = {"a", "nowhere"};
  expect_path(b, "nodes[4].extras.cullkit_portal");
  b = two_rooms();
  b.doc["nodes"][4]["extras"]["cullkit_portal_quad"][1] = {2.0, 1, 0};  // not planar
  expect_path(b, "nodes[4].extras.cullkit_portal_quad");
  b = two_rooms();
  b.doc["nodes"][2]["extras"]["cullkit_cell"] = 7;
  expect_path(b, "nodes[2].extras.cullkit_cell");
  b = two_rooms();
  b.doc["nodes"][3]["extras"].erase("cullkit_cell_max");
  expect_path(b, "nodes[3].extras.cullkit_cell_max");
}

}  // namespace
