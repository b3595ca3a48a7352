// Scene graph: world transforms, own/subtree bounds, enclosure after random edits, incremental
// update equal to a from-scratch update_all(), and proof that only changed subtrees are touched.
#include <cullkit/scene/mesh_generators.hpp>
#include <cullkit/scene/scene_graph.hpp>

#include <gtest/gtest.h>

#include <test_data.hpp>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <stdexcept>
#include <vector>

namespace cullkit {
namespace {

constexpr float kTol = 2e-4f;

float tol(const glm::vec3& v) {
  return kTol * (1.0f + glm::length(v));
}

bool inside(const Aabb& box, const glm::vec3& p, float eps) {
  return glm::all(glm::greaterThanEqual(p, box.min - eps)) && glm::all(glm::lessThanEqual(p, box.max + eps));
}
bool inside(const Sphere& s, const glm::vec3& p, float eps) {
  return glm::length(p - s.center) <= s.radius + eps;
}
bool inside(const Obb& b, const glm::vec3& p, float eps) {
  const glm::vec3 d = p - b.center;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(glm::dot(d, b.axes[k])) > b.half_extents[k] + eps) return false;
  }
  return true;
}

/// Checks that `outer` encloses `inner` volume by volume (sphere in sphere, box corners in boxes).
void expect_encloses(const BoundingVolumes& outer, const BoundingVolumes& inner, NodeId node,
                     const char* what) {
  if (inner.empty()) return;
  ASSERT_FALSE(outer.empty()) << what << " node " << node;
  const float eps = tol(outer.aabb.max) + tol(outer.aabb.min);
  EXPECT_TRUE(inside(outer.aabb, inner.aabb.min, eps) && inside(outer.aabb, inner.aabb.max, eps))
      << what << " aabb, node " << node;
  EXPECT_LE(glm::length(inner.sphere.center - outer.sphere.center) + inner.sphere.radius,
            outer.sphere.radius + eps)
      << what << " sphere, node " << node;
  for (const glm::vec3& c : corners(inner.obb)) {
    EXPECT_TRUE(inside(outer.obb, c, eps)) << what << " obb, node " << node;
  }
}

struct Fixture {
  std::vector<Primitive> meshes;
  SceneGraph graph;
};

glm::quat random_rotation(std::mt19937& rng) {
  std::normal_distribution<float> g;
  return glm::normalize(glm::quat(g(rng), g(rng), g(rng), g(rng)));
}

LocalTransform random_local(std::mt19937& rng, bool matrix_form) {
  std::uniform_real_distribution<float> t(-20.0f, 20.0f), s(0.25f, 3.0f);
  const LocalTransform trs =
      LocalTransform::from_trs({t(rng), t(rng), t(rng)}, random_rotation(rng), {s(rng), s(rng), s(rng)});
  return matrix_form ? LocalTransform::from_matrix(trs.to_matrix()) : trs;
}

Fixture random_forest(std::size_t n, std::uint32_t seed) {
  Fixture f;
  f.meshes.push_back(make_box({1.0f, 0.2f, 3.0f}));
  f.meshes.push_back(make_uv_sphere(1.5f, 12, 6));
  f.meshes.push_back(make_torus(2.0f, 0.4f, 16, 8));
  f.meshes.push_back(make_platonic(PlatonicSolid::dodecahedron));
  for (const Primitive& p : f.meshes) (void)f.graph.add_mesh_bounds(bounding_volumes(p.positions));
  std::mt19937 rng(seed);
  f.graph.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    NodeId parent = invalid_node;
    if (i > 0 && rng() % 10 != 0) parent = static_cast<NodeId>(rng() % i);
    const std::int32_t mesh = rng() % 4 == 0 ? no_mesh : static_cast<std::int32_t>(rng() % f.meshes.size());
    (void)f.graph.add_node(parent, (i % 7 == 0) ? "named" : "", random_local(rng, rng() % 5 == 0), mesh);
  }
  return f;
}

/// World = parent world * local; own bounds = mesh bounds transformed; the subtree encloses its
/// own bounds and each child's subtree; every mesh vertex lies in its node's own volumes.
void check_invariants(const Fixture& f) {
  const SceneGraph& g = f.graph;
  for (NodeId n = 0; n < g.size(); ++n) {
    const glm::mat4 expected =
        g.parent(n) == invalid_node ? g.local(n).to_matrix() : g.world(g.parent(n)) * g.local(n).to_matrix();
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) ASSERT_NEAR(g.world(n)[c][r], expected[c][r], tol(expected[3]));
    if (g.mesh(n) == no_mesh) {
      EXPECT_TRUE(g.own_bounds(n).empty());
    } else {
      const BoundingVolumes& own = g.own_bounds(n);
      const float eps = tol(own.aabb.max) + tol(own.aabb.min);
      for (const glm::vec3& v : f.meshes[static_cast<std::size_t>(g.mesh(n))].positions) {
        const glm::vec3 w(g.world(n) * glm::vec4(v, 1.0f));
        ASSERT_TRUE(inside(own.aabb, w, eps) && inside(own.sphere, w, eps) && inside(own.obb, w, eps))
            << "node " << n;
      }
    }
    expect_encloses(g.subtree_bounds(n), g.own_bounds(n), n, "own in subtree");
    for (NodeId c = g.first_child(n); c != invalid_node; c = g.next_sibling(c)) {
      ASSERT_EQ(g.parent(c), n);
      ASSERT_GT(c, n) << "parent index must precede child";
      expect_encloses(g.subtree_bounds(n), g.subtree_bounds(c), n, "child subtree");
    }
    if (::testing::Test::HasFatalFailure()) return;
  }
}

bool same_bits(const void* a, const void* b, std::size_t bytes) {
  return std::memcmp(a, b, bytes) == 0;
}

/// The incremental result must be bit-identical to recomputing everything.
void expect_equal_to_full_update(const SceneGraph& g) {
  SceneGraph full = g;
  full.update_all();
  std::size_t mismatches = 0;
  for (NodeId n = 0; n < g.size(); ++n) {
    if (!same_bits(&g.world(n), &full.world(n), sizeof(glm::mat4))) ++mismatches;
    const BoundingVolumes &a = g.subtree_bounds(n), &b = full.subtree_bounds(n);
    if (!same_bits(&a.aabb, &b.aabb, sizeof(Aabb)) || !same_bits(&a.sphere, &b.sphere, sizeof(Sphere)) ||
        !same_bits(&a.obb, &b.obb, sizeof(Obb))) {
      ++mismatches;
    }
  }
  EXPECT_EQ(mismatches, 0u);
}

TEST(SceneGraph, BuildsForestAndBounds) {
  Fixture f = random_forest(2000 / test::sanitizer_divisor(), 1);
  EXPECT_TRUE(f.graph.needs_update());
  f.graph.update();
  EXPECT_FALSE(f.graph.needs_update());
  check_invariants(f);
  EXPECT_EQ(f.graph.name(0), "named");
  EXPECT_EQ(f.graph.name(1), "");
}

TEST(SceneGraph, RandomEditsKeepEnclosureAndMatchFullUpdate) {
  Fixture f = random_forest(3000 / test::sanitizer_divisor(), 2);
  f.graph.update();
  std::mt19937 rng(7);
  for (int round = 0; round < 12; ++round) {
    const std::size_t moves = 1 + rng() % 40;
    for (std::size_t k = 0; k < moves; ++k) {
      const auto n = static_cast<NodeId>(rng() % f.graph.size());
      LocalTransform l = f.graph.local(n);
      switch (rng() % 3) {
        case 0:
          l.translation += glm::vec3(5.0f, -3.0f, 1.0f);
          break;  // move
        case 1:
          l.scale *= 1.7f;
          break;  // scale
        default:
          l.rotation = glm::normalize(random_rotation(rng) * l.rotation);  // rotate
      }
      if (l.use_matrix)
        l = LocalTransform::from_matrix(glm::translate(glm::mat4(1.0f), glm::vec3(1, 2, 3)) * l.matrix);
      f.graph.set_local(n, l);
    }
    f.graph.update();
    check_invariants(f);
    expect_equal_to_full_update(f.graph);
    if (HasFatalFailure()) return;
  }
}

TEST(SceneGraph, UpdateTouchesOnlyChangedSubtreesAndAncestors) {
  Fixture f = random_forest(4000 / test::sanitizer_divisor(), 3);
  SceneGraph& g = f.graph;
  g.update();
  g.update();
  EXPECT_EQ(g.last_update_count(), 0u) << "nothing changed";
  EXPECT_EQ(g.last_refit_count(), 0u);

  std::mt19937 rng(11);
  for (int round = 0; round < 20; ++round) {
    std::set<NodeId> moved;
    const std::size_t k = 1 + rng() % 8;
    while (moved.size() < k) moved.insert(static_cast<NodeId>(rng() % g.size()));
    for (NodeId n : moved) g.set_local(n, random_local(rng, false));
    // Brute force: recomputed = union of moved subtrees; refitted = that plus all ancestors.
    std::vector<char> in_subtree(g.size(), 0), refit(g.size(), 0);
    for (NodeId n = 0; n < g.size(); ++n) {
      in_subtree[n] = moved.count(n) != 0 || (g.parent(n) != invalid_node && in_subtree[g.parent(n)]);
    }
    for (NodeId n = 0; n < g.size(); ++n) {
      if (!in_subtree[n]) continue;
      refit[n] = 1;
      for (NodeId p = g.parent(n); p != invalid_node; p = g.parent(p)) refit[p] = 1;
    }
    std::size_t expect_update = 0, expect_refit = 0;
    for (NodeId n = 0; n < g.size(); ++n) {
      expect_update += in_subtree[n] ? 1 : 0;
      expect_refit += refit[n] ? 1 : 0;
    }
    g.update();
    EXPECT_EQ(g.last_update_count(), expect_update);
    EXPECT_EQ(g.last_refit_count(), expect_refit);
  }
  expect_equal_to_full_update(g);
}

TEST(SceneGraph, MovingOnePercentOfALargeFlatHierarchyIsLocal) {
  // root -> 1000 groups -> 100 leaves: moving 1% of the leaves recomputes exactly those leaves
  // and refits only their groups and the root.
  SceneGraph g;
  const std::int32_t box = g.add_mesh_bounds(bounding_volumes(make_box(glm::vec3(0.5f)).positions));
  const std::size_t groups = 1000 / static_cast<std::size_t>(test::sanitizer_divisor()), per = 100;
  const NodeId root = g.add_node(invalid_node, "root", {});
  std::vector<NodeId> leaves;
  for (std::size_t i = 0; i < groups; ++i) {
    const NodeId grp =
        g.add_node(root, {}, LocalTransform::from_trs({float(i), 0, 0}, {1, 0, 0, 0}, glm::vec3(1)));
    for (std::size_t j = 0; j < per; ++j) {
      leaves.push_back(g.add_node(
          grp, {}, LocalTransform::from_trs({0, float(j), 0}, {1, 0, 0, 0}, glm::vec3(0.5f)), box));
    }
  }
  g.update();
  EXPECT_EQ(g.last_update_count(), g.size());
  std::mt19937 rng(5);
  std::set<NodeId> moved, parents;
  while (moved.size() < leaves.size() / 100) moved.insert(leaves[rng() % leaves.size()]);
  for (NodeId n : moved) {
    LocalTransform l = g.local(n);
    l.translation.z += 3.0f;
    g.set_local(n, l);
    parents.insert(g.parent(n));
  }
  g.update();
  EXPECT_EQ(g.last_update_count(), moved.size());
  EXPECT_EQ(g.last_refit_count(), moved.size() + parents.size() + 1);
  for (NodeId n : moved)
    EXPECT_NEAR(g.subtree_bounds(n).aabb.max.z, 3.0f + 0.25f, 1e-5f);  // Rounded outward.
  EXPECT_GE(g.subtree_bounds(root).aabb.max.z, 3.25f - 1e-5f);
  expect_equal_to_full_update(g);
}

TEST(SceneGraph, SetMeshBoundsUpdatesInstances) {
  SceneGraph g;
  const std::int32_t m = g.add_mesh_bounds(bounding_volumes(make_box(glm::vec3(1.0f)).positions));
  const NodeId a = g.add_node(invalid_node, {}, {}, m);
  const NodeId b = g.add_node(a, {}, LocalTransform::from_trs({10, 0, 0}, {1, 0, 0, 0}, glm::vec3(1)), m);
  g.update();
  EXPECT_NEAR(g.subtree_bounds(a).aabb.max.x, 11.0f, 1e-4f);  // Rounded outward (~1e-6 relative).
  g.set_mesh_bounds(m, bounding_volumes(make_box(glm::vec3(2.0f)).positions));
  g.update();
  EXPECT_EQ(g.last_update_count(), 2u);
  EXPECT_NEAR(g.own_bounds(b).aabb.max.x, 12.0f, 1e-4f);
  EXPECT_NEAR(g.subtree_bounds(a).aabb.max.x, 12.0f, 1e-4f);
}

TEST(SceneGraph, StructureAndErrors) {
  SceneGraph g;
  EXPECT_EQ(g.depth(), 0u);
  EXPECT_THROW((void)g.add_node(0, {}, {}), std::out_of_range);
  const NodeId r = g.add_node(invalid_node, "r", {});
  const NodeId a = g.add_node(r, "a", {});
  const NodeId b = g.add_node(r, "b", {});
  const NodeId c = g.add_node(b, {}, {});
  EXPECT_THROW((void)g.add_node(17, {}, {}), std::out_of_range);
  EXPECT_THROW((void)g.add_node(r, {}, {}, 0), std::out_of_range) << "mesh 0 is not registered";
  EXPECT_THROW(g.set_local(99, {}), std::out_of_range);
  EXPECT_EQ(g.first_child(r), a);
  EXPECT_EQ(g.next_sibling(a), b);
  EXPECT_EQ(g.next_sibling(b), invalid_node);
  EXPECT_EQ(g.first_child(b), c);
  EXPECT_EQ(g.parent(c), b);
  EXPECT_EQ(g.depth(), 2u);
  EXPECT_EQ(g.name(a), "a");
  EXPECT_EQ(g.name(c), "");
  g.update();
  EXPECT_TRUE(g.subtree_bounds(r).empty()) << "no geometry anywhere";
}

TEST(LocalTransform, TrsMatchesMatrixProduct) {
  std::mt19937 rng(3);
  for (int i = 0; i < 100; ++i) {
    const LocalTransform l = random_local(rng, false);
    const glm::mat4 ref = glm::translate(glm::mat4(1.0f), l.translation) * glm::mat4_cast(l.rotation) *
                          glm::scale(glm::mat4(1.0f), l.scale);
    const glm::mat4 m = l.to_matrix();
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) EXPECT_NEAR(m[c][r], ref[c][r], 1e-4f);
    EXPECT_EQ(LocalTransform::from_matrix(ref).to_matrix(), ref);
  }
}

}  // namespace
}  // namespace cullkit
