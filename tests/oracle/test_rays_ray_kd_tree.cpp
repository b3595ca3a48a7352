// RayKdTree (the leaf-ordered 4-wide layout prepare_triangles() builds for a KdTree) against the
// KdTree's own scalar traversal (same tree, same cells: the same t bit for bit on every ray, the
// same triangle except on exact ties) and against Embree, on generated triangle sets and several
// build configurations; leaves too large for the node's count bits, resident triangles,
// degenerate input, untraceable rays and concurrent queries.
#include <cullkit/oracle/embree_scene.hpp>
#include <cullkit/oracle/ray_check.hpp>
#include <cullkit/spatial/kd_tree.hpp>
#include <cullkit/spatial/ray_kd_tree.hpp>
#include <cullkit/spatial/triangle_rays.hpp>

#include <gtest/gtest.h>

#include "ray_layout_checks.hpp"
#include "ray_test_meshes.hpp"
#include "test_data.hpp"

namespace {

using namespace cullkit;

const std::size_t divisor = static_cast<std::size_t>(cullkit::test::sanitizer_divisor());

// Every ray: RayKdTree's t equals the scalar traversal's bit for bit; a different triangle is
// only allowed at that same t (an exact tie the reference test confirms); the hit agrees with
// Embree by the rules, and so does occlusion where the closest hits agree.
void check_against_reference(const RayKdTree& layout, const KdTree& tree, const EmbreeScene& oracle,
                             std::span<const Ray> rays, const std::string& what) {
  const TriangleMeshView mesh{oracle.positions(), oracle.indices()};
  std::size_t other_t = 0, not_tie = 0, mismatches = 0, any_differ = 0, hits = 0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const RayHit w = layout.closest_hit(rays[i]);
    TriangleIntersector scalar{mesh};
    const RayHit r = tree.closest_hit(rays[i], scalar);
    hits += r.hit() ? 1 : 0;
    if (w.t != r.t) {
      if (++other_t <= 3) ADD_FAILURE() << what << " ray " << i << ": t " << w.t << " vs reference " << r.t;
    } else if (w.id != r.id) {
      TriangleIntersector probe{mesh};
      not_tie += probe(w.id, rays[i]) != w.t ? 1 : 0;
    }
    const OracleHit ref = oracle.intersect(rays[i]);
    const HitAgreement agreement = compare_hits(rays[i], ref, w.id, w.t, mesh.positions, mesh.indices);
    mismatches += agreement == HitAgreement::mismatch ? 1 : 0;
    if (agreement == HitAgreement::same)
      any_differ += layout.any_hit(rays[i]) != oracle.occluded(rays[i]) ? 1 : 0;
  }
  EXPECT_EQ(other_t, 0u) << what;
  EXPECT_EQ(not_tie, 0u) << what;
  EXPECT_EQ(mismatches, 0u) << what;
  EXPECT_EQ(any_differ, 0u) << what;
  EXPECT_GT(hits, rays.size() / 4) << what << ": the ray mix must hit the geometry often";
}

void check_set(const cullkit::test::TriangleSet& set, std::size_t ray_count, std::uint64_t seed) {
  SCOPED_TRACE(set.name);
  const EmbreeScene oracle = EmbreeScene::from_triangles(set.positions, set.indices);
  const TriangleMeshView mesh{oracle.positions(), oracle.indices()};
  const std::vector<Ray> rays = make_ray_mix(set.positions, set.indices, ray_count, seed);
  KdTreeConfig clipped;
  clipped.clip_triangles = true;
  KdTreeConfig median;
  median.split = KdSplit::median;
  KdTreeConfig wide_groups = KdTreeConfig::for_rays();
  wide_groups.leaf_group = 16;  // leaves of many blocks
  const std::pair<const char*, KdTreeConfig> configs[] = {{"default", KdTreeConfig{}},
                                                          {"for_rays", KdTreeConfig::for_rays()},
                                                          {"clipped", clipped},
                                                          {"median", median},
                                                          {"group 16", wide_groups}};
  for (const auto& [name, config] : configs) {
    const KdTree tree = KdTree::build(mesh, config);
    const RayKdTree layout = RayKdTree::build(tree, mesh);
    EXPECT_GE(layout.block_count() * 4, mesh.triangle_count()) << name;
    EXPECT_GT(layout.memory_bytes(), layout.block_count() * sizeof(TriangleBlock) - 1) << name;
    check_against_reference(layout, tree, oracle, rays, set.name + " " + name);
  }
}

constexpr std::size_t total_rays = 40000;

TEST(RayKdTreeVsReference, GeneratedSets) {
  check_set(cullkit::test::heightfield(48, 1), total_rays / 4 / divisor, 21);
  check_set(cullkit::test::triangle_soup(2000, 2), total_rays / 4 / divisor, 22);
  check_set(cullkit::test::box_city(200, 3), total_rays / 4 / divisor, 23);
  check_set(cullkit::test::axis_grid(30), total_rays / 4 / divisor, 24);
}

// prepare_triangles() gives the RayKdTree for a KdTree, and closest_triangle_hit() goes through it.
TEST(RayKdTree, IsTheKdTreeRayLayout) {
  const auto set = cullkit::test::triangle_soup(500, 5);
  const TriangleMeshView mesh{set.positions, set.indices};
  const KdTree tree = KdTree::build(mesh, KdTreeConfig::for_rays());
  const auto layout = prepare_triangles(tree, mesh);
  static_assert(std::is_same_v<std::remove_cvref_t<decltype(layout)>, RayKdTree>);
  static_assert(RayLayout<RayKdTree>);
  for (const Ray& r : make_ray_mix(set.positions, set.indices, 500, 6)) {
    const RayHit a = closest_triangle_hit(tree, layout, r);
    const RayHit b = layout.closest_hit(r);
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.t, b.t);
    EXPECT_EQ(any_triangle_hit(tree, layout, r), layout.any_hit(r));
  }
}

// A stack of triangles with one bounding box cannot be split: its leaf holds more triangles than
// the node's count bits store (RayKdNode::count_overflow), so the count comes from large_leaves().
// All but the last are the lower half of the unit square, hit at the same t (the tie goes to the
// smallest id); the last is the upper half, the only one a ray through (0.75, 0.75) hits, so a
// truncated count would miss it.
TEST(RayKdTree, LeafLargerThanTheCountBits) {
  const std::uint32_t stacked = RayKdNode::count_overflow + 500;
  std::vector<glm::vec3> positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  std::vector<std::uint32_t> indices;
  for (std::uint32_t i = 0; i + 1 < stacked; ++i) indices.insert(indices.end(), {0u, 1u, 2u});
  indices.insert(indices.end(), {3u, 2u, 1u});
  // A few triangles far away make the root split, so the stack is a child leaf.
  for (int k = 0; k < 8; ++k) {
    const auto base = static_cast<std::uint32_t>(positions.size());
    const float x = 50.0f + 3.0f * static_cast<float>(k);
    positions.insert(positions.end(), {{x, 0, 0}, {x + 1, 0, 0}, {x, 1, 0}});
    indices.insert(indices.end(), {base, base + 1, base + 2});
  }
  const TriangleMeshView mesh{positions, indices};
  const KdTree tree = KdTree::build(mesh);
  const RayKdTree layout = RayKdTree::build(tree, mesh);
  ASSERT_EQ(layout.large_leaves().size(), 1u);
  EXPECT_EQ(layout.large_leaves()[0].triangles, stacked);
  EXPECT_FALSE(layout.nodes().empty());
  const Ray down{{0.25f, 0.25f, 2.0f}, {0.0f, 0.0f, -1.0f}};
  const RayHit h = layout.closest_hit(down);
  ASSERT_TRUE(h.hit());
  EXPECT_EQ(h.id, 0u);
  EXPECT_FLOAT_EQ(h.t, 2.0f);
  EXPECT_TRUE(layout.any_hit(down));
  const Ray upper{{0.75f, 0.75f, 2.0f}, {0.0f, 0.0f, -1.0f}};
  const RayHit last = layout.closest_hit(upper);
  EXPECT_EQ(last.id, stacked - 1u);
  EXPECT_FLOAT_EQ(last.t, 2.0f);
  EXPECT_TRUE(layout.any_hit(upper));
  // The far triangles are in other leaves.
  const RayHit far = layout.closest_hit(Ray{{59.25f, 0.25f, 2.0f}, {0.0f, 0.0f, -1.0f}});
  EXPECT_EQ(far.id, stacked + 3u);
}

// A ground spanning the whole scene stays resident at inner nodes; its triangles are tested
// there and rays agree with the reference and Embree.
TEST(RayKdTree, ResidentTriangles) {
  auto set = cullkit::test::triangle_soup(1500, 7);
  const auto base = static_cast<std::uint32_t>(set.positions.size());
  set.positions.insert(set.positions.end(),
                       {{-100, -2, -100}, {100, -2, -100}, {100, -2, 100}, {-100, -2, 100}});
  set.indices.insert(set.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  const EmbreeScene oracle = EmbreeScene::from_triangles(set.positions, set.indices);
  const TriangleMeshView mesh{oracle.positions(), oracle.indices()};
  const KdTree tree = KdTree::build(mesh);
  ASSERT_FALSE(tree.resident().empty());
  const RayKdTree layout = RayKdTree::build(tree, mesh);
  EXPECT_FALSE(layout.resident().empty());
  for (std::size_t i = 1; i < layout.resident().size(); ++i) {
    EXPECT_LT(layout.resident()[i - 1].key, layout.resident()[i].key);
  }
  check_against_reference(layout, tree, oracle, make_ray_mix(set.positions, set.indices, 8000 / divisor, 8),
                          "soup on a ground");
}

TEST(RayKdTree, DegenerateInputAndRays) {
  const TriangleMeshView empty{};
  const RayKdTree none = prepare_triangles(KdTree::build(empty), empty);
  EXPECT_EQ(none.root(), RayKdNode::empty);
  EXPECT_FALSE(none.closest_hit(Ray{}).hit());
  EXPECT_FALSE(none.any_hit(Ray{}));
  EXPECT_FALSE(RayKdTree{}.closest_hit(Ray{{0, 0, 1}, {0, 0, -1}}).hit());

  // One triangle: the root is a leaf.
  const cullkit::test::OneTriangle one;
  const RayKdTree layout = prepare_triangles(KdTree::build(one.mesh()), one.mesh());
  EXPECT_TRUE(layout.nodes().empty());
  EXPECT_NE(layout.root() & RayKdNode::leaf_flag, 0u);
  cullkit::test::expect_one_triangle_behaviour(layout);
  cullkit::test::expect_point_triangles_never_hit<KdTree>();
}

TEST(RayKdTree, ConcurrentQueriesAgree) {
  const auto set = cullkit::test::box_city(150, 8);
  const TriangleMeshView mesh{set.positions, set.indices};
  const KdTree tree = KdTree::build(mesh, KdTreeConfig::for_rays());
  const RayKdTree layout = prepare_triangles(tree, mesh);
  const std::vector<Ray> rays = make_ray_mix(set.positions, set.indices, 4000 / divisor, 9);
  cullkit::test::expect_concurrent_queries_agree(layout, rays);
  cullkit::test::expect_concurrent_batches_agree(layout, rays);
}

// closest_hits()/any_hits() in every mode equal closest_hit()/any_hit() ray for ray: on the
// generated sets (trees with small and many-block leaves, and resident triangles), with
// untraceable rays mixed in, on a root leaf and on an empty layout.
TEST(RayKdTree, BatchesEqualSingleRays) {
  KdTreeConfig wide_groups = KdTreeConfig::for_rays();
  wide_groups.leaf_group = 16;
  cullkit::test::for_each_batch_set(
      3001 / divisor, [&](const TriangleMeshView& mesh, std::span<const Ray> rays) {
        for (const KdTreeConfig& config : {KdTreeConfig{}, KdTreeConfig::for_rays(), wide_groups}) {
          cullkit::test::expect_batches_equal_single_rays(RayKdTree::build(KdTree::build(mesh, config), mesh),
                                                          rays);
        }
      });
  const cullkit::test::OneTriangle one;
  const RayKdTree root_leaf = prepare_triangles(KdTree::build(one.mesh()), one.mesh());
  cullkit::test::expect_root_leaf_and_empty_batches(root_leaf);
}

}  // namespace
