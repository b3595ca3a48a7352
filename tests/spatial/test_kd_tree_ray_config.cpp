// KdTreeConfig::leaf_group (leaf cost per group of references, for 4-wide leaf tests) and the
// for_rays() preset: grouping changes only the tree's shape (fewer, larger leaves), never what a
// query finds; out-of-range groups are clamped to 1..16.
#include <cullkit/spatial/kd_tree.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "spatial_test_support.hpp"

namespace {

using namespace cullkit;

// Byte equality of two trees' nodes and references.
bool same_tree(const KdTree& a, const KdTree& b) {
  return cullkit::test::same_bytes(a.nodes(), b.nodes()) &&
         cullkit::test::same_bytes(a.references(), b.references());
}

TEST(KdTreeRayConfig, ForRaysPreset) {
  const KdTreeConfig c = KdTreeConfig::for_rays();
  EXPECT_TRUE(c.clip_triangles);
  EXPECT_EQ(c.leaf_group, 4u);
  EXPECT_GT(c.traversal_cost, KdTreeConfig{}.traversal_cost);
  EXPECT_EQ(c.split, KdSplit::sah);
}

TEST(KdTreeRayConfig, GroupedLeafCostMakesFewerLargerLeavesAndSameAnswers) {
  const auto prims = cullkit::test::random_boxes(20000, 3);
  KdTreeConfig grouped;
  grouped.leaf_group = 4;
  const KdTree plain = KdTree::build(prims);
  const KdTree wide = KdTree::build(prims, grouped);
  const IndexStats ps = plain.stats(), ws = wide.stats();
  EXPECT_LT(ws.leaves, ps.leaves);
  EXPECT_LT(ws.references_per_primitive, ps.references_per_primitive);
  // Overlap queries equal brute force on both trees.
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-100.0f, 100.0f);
  QueryScratch scratch;
  for (int q = 0; q < 200; ++q) {
    const glm::vec3 c(u(rng), u(rng), u(rng));
    const Aabb box{c - glm::vec3(6.0f), c + glm::vec3(6.0f)};
    std::vector<PrimitiveId> expected, a, b;
    for (const BoxPrimitive& p : prims) {
      if (detail::boxes_overlap(p.bounds, box)) expected.push_back(p.id);
    }
    plain.overlap(
        box, [&](PrimitiveId id) { a.push_back(id); }, scratch);
    wide.overlap(
        box, [&](PrimitiveId id) { b.push_back(id); }, scratch);
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    std::sort(expected.begin(), expected.end());
    ASSERT_EQ(a, expected);
    ASSERT_EQ(b, expected);
  }
}

TEST(KdTreeRayConfig, GroupsAreClamped) {
  const auto prims = cullkit::test::random_boxes(3000, 4);
  KdTreeConfig zero, one, huge, sixteen;
  zero.leaf_group = 0;
  one.leaf_group = 1;
  huge.leaf_group = 1000;
  sixteen.leaf_group = 16;
  EXPECT_TRUE(same_tree(KdTree::build(prims, zero), KdTree::build(prims, one)));
  EXPECT_TRUE(same_tree(KdTree::build(prims, huge), KdTree::build(prims, sixteen)));
  EXPECT_FALSE(same_tree(KdTree::build(prims, one), KdTree::build(prims, sixteen)));
}

}  // namespace
