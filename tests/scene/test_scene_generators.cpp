// Generated scenes: determinism, object counts, bounds, the rooms' cells and portals, and spec
// parsing errors.
#include <cullkit/scene/load_error.hpp>
#include <cullkit/scene/open_scene.hpp>
#include <cullkit/scene/scene_generators.hpp>

#include <gtest/gtest.h>

#include <test_data.hpp>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cstring>
#include <set>
#include <string>

namespace cullkit {
namespace {

bool same_stats(const SceneStats& a, const SceneStats& b) {
  return a.nodes == b.nodes && a.mesh_nodes == b.mesh_nodes && a.meshes == b.meshes &&
         a.primitives == b.primitives && a.vertices == b.vertices && a.mesh_triangles == b.mesh_triangles &&
         a.scene_triangles == b.scene_triangles && std::memcmp(&a.bounds, &b.bounds, sizeof(Aabb)) == 0 &&
         a.closed_meshes == b.closed_meshes;
}

/// Every node's world transform is bit-identical between two scenes.
bool same_worlds(const Scene& a, const Scene& b) {
  if (a.graph.size() != b.graph.size()) return false;
  return std::memcmp(a.graph.world_transforms().data(), b.graph.world_transforms().data(),
                     a.graph.size() * sizeof(glm::mat4)) == 0;
}

/// Root subtree bounds enclose every instance's own bounds, and the exact stats box.
void expect_bounds_enclose_instances(const Scene& s) {
  ASSERT_GT(s.graph.size(), 0u);
  const Aabb& all = s.graph.subtree_bounds(0).aabb;
  for (NodeId n : s.mesh_instances()) {
    const Aabb& own = s.graph.own_bounds(n).aabb;
    ASSERT_FALSE(own.empty());
    ASSERT_TRUE(contains(all, own)) << "node " << n;
  }
  const SceneStats st = compute_stats(s);
  const glm::vec3 eps(1e-3f);
  EXPECT_TRUE(glm::all(glm::lessThanEqual(all.min, st.bounds.min + eps)) &&
              glm::all(glm::greaterThanEqual(all.max, st.bounds.max - eps)));
}

class GeneratorTest : public ::testing::TestWithParam<std::string> {};

TEST_P(GeneratorTest, DeterministicCountsAndBounds) {
  for (std::size_t n : {10u, 1000u, 20000u / static_cast<unsigned>(test::sanitizer_divisor())}) {
    const std::string spec = GetParam() + ":n=" + std::to_string(n) + ",seed=42";
    const Scene a = generate_scene(spec), b = generate_scene("gen:" + spec);
    EXPECT_TRUE(same_stats(compute_stats(a), compute_stats(b))) << spec;
    EXPECT_TRUE(same_worlds(a, b)) << spec;
    const Scene other = generate_scene(GetParam() + ":n=" + std::to_string(n) + ",seed=43");
    EXPECT_FALSE(same_worlds(a, other)) << "the seed must matter: " << spec;
    const std::size_t instances = a.mesh_instances().size();
    EXPECT_EQ(instances, GetParam() == "city" ? n + 1 : n) << spec;  // the city adds its ground
    EXPECT_LE(a.meshes.size(), 8u) << "instances share a few meshes";
    EXPECT_FALSE(a.graph.needs_update());
    const SceneStats st = compute_stats(a);
    EXPECT_EQ(st.mesh_nodes, instances);
    EXPECT_EQ(st.closed_meshes, st.meshes) << "generated meshes are closed";
    expect_bounds_enclose_instances(a);
    for (const Mesh& m : a.meshes)
      for (const Primitive& p : m.primitives) EXPECT_TRUE(p.backface_safe) << m.name;
  }
}

INSTANTIATE_TEST_SUITE_P(All, GeneratorTest, ::testing::Values("city", "rooms", "scatter"));

TEST(Generators, ScatterClusteredDiffersFromUniformAndStaysInCube) {
  const Scene u = generate_scatter({.objects = 5000, .seed = 3, .clustered = false, .extent = 50.0f});
  const Scene c = generate_scatter({.objects = 5000, .seed = 3, .clustered = true, .extent = 50.0f});
  EXPECT_EQ(u.mesh_instances().size(), 5000u);
  EXPECT_EQ(c.mesh_instances().size(), 5000u);
  // Centres inside the cube (objects reach at most 2 * 0.5 beyond it).
  for (const Scene* s : {&u, &c}) {
    for (NodeId n : s->mesh_instances()) {
      const glm::vec3 p(s->graph.world(n)[3]);
      ASSERT_LE(std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}), 50.0f + 1e-3f);
    }
  }
  // Clustering concentrates objects: the mean nearest-grid-cell occupancy is much higher.
  auto max_cell = [](const Scene& s) {
    std::vector<int> cells(10 * 10 * 10, 0);
    for (NodeId n : s.mesh_instances()) {
      const glm::vec3 p = (glm::vec3(s.graph.world(n)[3]) + 50.0f) / 10.0f;
      const glm::ivec3 i = glm::clamp(glm::ivec3(p), 0, 9);
      ++cells[static_cast<std::size_t>((i.z * 10 + i.y) * 10 + i.x)];
    }
    return *std::max_element(cells.begin(), cells.end());
  };
  EXPECT_GT(max_cell(c), 3 * max_cell(u));
  // All four mesh kinds occur.
  std::set<std::int32_t> used;
  for (NodeId n : u.mesh_instances()) used.insert(u.graph.mesh(n));
  EXPECT_EQ(used.size(), 4u);
}

TEST(Generators, CityBuildingsStandOnTheGroundWithVariedHeights) {
  const Scene s = generate_city({.objects = 2500, .seed = 9});
  float lo = 1e9f, hi = 0.0f;
  const auto inst = s.mesh_instances();
  const Aabb ground = s.graph.own_bounds(inst[0]).aabb;
  EXPECT_NEAR(ground.max.y, 0.0f, 1e-4f);
  for (std::size_t i = 1; i < inst.size(); ++i) {
    const Aabb b = s.graph.own_bounds(inst[i]).aabb;
    EXPECT_NEAR(b.min.y, 0.0f, 1e-3f);
    EXPECT_LE(b.max.y, 60.0f + 1e-3f);
    EXPECT_TRUE(b.min.x >= ground.min.x && b.max.x <= ground.max.x && b.min.z >= ground.min.z &&
                b.max.z <= ground.max.z);
    lo = std::min(lo, b.max.y);
    hi = std::max(hi, b.max.y);
  }
  EXPECT_GT(hi, 4.0f * lo) << "heights must vary";
  // Buildings do not overlap (one per lot, streets between them).
  for (std::size_t i = 1; i < std::min<std::size_t>(inst.size(), 300); ++i) {
    for (std::size_t j = i + 1; j < std::min<std::size_t>(inst.size(), 300); ++j) {
      const Aabb a = s.graph.own_bounds(inst[i]).aabb, b = s.graph.own_bounds(inst[j]).aabb;
      const bool apart = a.max.x < b.min.x || b.max.x < a.min.x || a.max.z < b.min.z || b.max.z < a.min.z;
      ASSERT_TRUE(apart) << i << " " << j;
    }
  }
}

TEST(Generators, RoomsCellsPartitionThePlanAndPortalsJoinNeighbours) {
  const RoomsParams params{.objects = 3000, .seed = 5, .rooms = 0, .room_size = 8.0f, .wall_height = 3.0f};
  const Scene s = generate_rooms(params);
  ASSERT_EQ(s.cells.size(), 150u);
  EXPECT_EQ(s.mesh_instances().size(), 3000u);
  // Cells: equal-size boxes, pairwise interior-disjoint, whose volumes add up to their union box.
  Aabb all;
  double volume = 0.0;
  for (const Cell& c : s.cells) {
    all.expand(c.bounds);
    volume += c.bounds.volume();
    EXPECT_NEAR(c.bounds.size().x, 8.0f, 1e-4f);
    EXPECT_NEAR(c.bounds.size().y, 3.0f, 1e-4f);
  }
  for (std::size_t i = 0; i < s.cells.size(); ++i) {
    for (std::size_t j = i + 1; j < s.cells.size(); ++j) {
      const Aabb &a = s.cells[i].bounds, &b = s.cells[j].bounds;
      const glm::vec3 overlap = glm::min(a.max, b.max) - glm::max(a.min, b.min);
      ASSERT_FALSE(overlap.x > 1e-4f && overlap.y > 1e-4f && overlap.z > 1e-4f) << i << " " << j;
    }
  }
  // Every mesh node is in exactly one cell and inside that cell's box.
  std::vector<int> owner(s.graph.size(), 0);
  for (const Cell& c : s.cells) {
    for (NodeId n : c.nodes) {
      ++owner[n];
      const Aabb b = s.graph.own_bounds(n).aabb;
      EXPECT_TRUE(contains(Aabb{c.bounds.min - 1e-3f, c.bounds.max + 1e-3f}, b)) << c.name << " node " << n;
    }
  }
  for (NodeId n : s.mesh_instances()) EXPECT_EQ(owner[n], 1) << "node " << n;
  // Portals: a planar quad on the shared face of two adjacent cells, inside that face.
  ASSERT_GE(s.portals.size(), s.cells.size() - 1);
  std::vector<std::set<std::uint32_t>> adj(s.cells.size());
  for (const Portal& p : s.portals) {
    ASSERT_EQ(p.polygon.size(), 4u);
    ASSERT_LT(p.cells[0], s.cells.size());
    ASSERT_LT(p.cells[1], s.cells.size());
    ASSERT_NE(p.cells[0], p.cells[1]);
    const Aabb &a = s.cells[p.cells[0]].bounds, &b = s.cells[p.cells[1]].bounds;
    const Aabb face{glm::max(a.min, b.min), glm::min(a.max, b.max)};
    const glm::vec3 ext = face.size();
    const int flat = (std::abs(ext.x) < 1e-4f) + (std::abs(ext.y) < 1e-4f) + (std::abs(ext.z) < 1e-4f);
    ASSERT_EQ(flat, 1) << "cells must share exactly one face";
    for (const glm::vec3& v : p.polygon) EXPECT_TRUE(contains(Aabb{face.min - 1e-4f, face.max + 1e-4f}, v));
    const glm::vec3 n = glm::cross(p.polygon[1] - p.polygon[0], p.polygon[2] - p.polygon[0]);
    EXPECT_GT(glm::length(n), 0.5f) << "non-degenerate doorway";
    adj[p.cells[0]].insert(p.cells[1]);
    adj[p.cells[1]].insert(p.cells[0]);
    // No wall crosses the doorway: its centre (lifted) lies outside every wall of both cells.
    glm::vec3 centre(0.0f);
    for (const glm::vec3& v : p.polygon) centre += v * 0.25f;
    for (std::uint32_t cell : p.cells) {
      for (NodeId w : s.cells[cell].nodes) EXPECT_FALSE(contains(s.graph.own_bounds(w).aabb, centre));
    }
  }
  // All rooms reachable through portals (spanning tree), with some extra loops.
  std::vector<char> seen(s.cells.size(), 0);
  std::vector<std::uint32_t> stack{0};
  seen[0] = 1;
  while (!stack.empty()) {
    const std::uint32_t c = stack.back();
    stack.pop_back();
    for (std::uint32_t d : adj[c]) {
      if (!seen[d]) {
        seen[d] = 1;
        stack.push_back(d);
      }
    }
  }
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), static_cast<long>(s.cells.size()));
  EXPECT_GT(s.portals.size(), s.cells.size() - 1) << "a few extra doors make loops";
}

TEST(Generators, BadSpecsAreLoadErrors) {
  const char* bad[] = {"gen:castle:n=10",   "city:n=0",       "city:n=1000001", "city:n=abc",
                       "city:n=12x",        "city:size=3",    "city:n=10,n=20", "scatter:clustered=2",
                       "city:block=nan",    "city:street=30", "rooms:n=3",      "rooms:n=100,rooms=50",
                       "scatter:extent=-1", "city:n",         "city:=5",        "city:n=-5"};
  for (const char* spec : bad) {
    try {
      (void)generate_scene(spec);
      ADD_FAILURE() << spec << " was accepted";
    } catch (const LoadError& e) {
      EXPECT_EQ(e.file(), spec);
      EXPECT_FALSE(e.reason().empty());
      EXPECT_EQ(std::string(e.what()).rfind(spec, 0), 0u) << e.what();
    }
  }
  try {
    (void)generate_scene("city:n=0");
  } catch (const LoadError& e) {
    EXPECT_EQ(e.json_path(), "n");
    EXPECT_NE(e.reason().find("1000000"), std::string::npos) << e.reason();
  }
  try {
    (void)generate_scene("city:sizee=3");
  } catch (const LoadError& e) {
    EXPECT_NE(e.reason().find("sizee"), std::string::npos) << e.reason();
  }
}

TEST(Generators, DefaultsAndOpenScene) {
  const Scene s = open_scene("gen:scatter:n=50");
  EXPECT_EQ(s.mesh_instances().size(), 50u);
  const Scene d = generate_scene("rooms");
  EXPECT_EQ(d.mesh_instances().size(), RoomsParams{}.objects);
  EXPECT_FALSE(d.portals.empty());
}

TEST(Generators, MillionObjectsShareMeshes) {
  if (test::sanitizer_divisor() > 1) GTEST_SKIP() << "too slow under the sanitizers";
  const Scene s = generate_scene("scatter:n=1000000,seed=1");
  EXPECT_EQ(s.mesh_instances().size(), 1000000u);
  EXPECT_EQ(s.meshes.size(), 4u);
  EXPECT_EQ(s.graph.name(s.mesh_instances().back()), "");
}

}  // namespace
}  // namespace cullkit
