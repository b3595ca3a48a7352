// Stated depth limits are enforced: under a config that asks for far deeper trees, degenerate
// inputs (an exponential sequence of positions, a long row of disjoint boxes) stop at each
// builder's depth limit, which the traversal stacks are sized for, and queries still equal brute
// force.
#include <cullkit/spatial/bsp.hpp>
#include <cullkit/spatial/bvh.hpp>
#include <cullkit/spatial/kd_tree.hpp>

#include "spatial_test_support.hpp"

#include <cmath>
#include <vector>

namespace cullkit {
namespace {

using test::expect_object_queries_match;

// Boxes at 100 * 0.97^i along a diagonal, sized in proportion: every binned or median split
// leaves nearly all of them on one side, so an unclamped BVH reaches depth ~100 on 2000 boxes.
std::vector<BoxPrimitive> exponential_sequence(std::size_t n) {
  std::vector<BoxPrimitive> out;
  for (std::size_t i = 0; i < n; ++i) {
    const float x = 100.0f * std::pow(0.97f, static_cast<float>(i));
    const glm::vec3 centre(x, 0.5f * x, -x), half(0.01f * x);
    out.push_back({static_cast<PrimitiveId>(7 + 2 * i), Aabb{centre - half, centre + half}});
  }
  return out;
}

// Disjoint unit boxes in a row along x (a BSP without a balance cost peels them off one by one).
std::vector<BoxPrimitive> row_of_boxes(std::size_t n) {
  std::vector<BoxPrimitive> out;
  for (std::size_t i = 0; i < n; ++i) {
    const glm::vec3 centre(3.0f * static_cast<float>(i) - 90.0f, 0.0f, 0.0f);
    out.push_back({static_cast<PrimitiveId>(i), Aabb{centre - glm::vec3(1.0f), centre + glm::vec3(1.0f)}});
  }
  return out;
}

constexpr std::uint32_t deep = 100000;  // far beyond any stack

TEST(DepthLimits, BvhClampsMaxDepthOnAnExponentialSequence) {
  const auto prims = exponential_sequence(2000);
  BvhConfig cfg;
  cfg.max_depth = deep;
  cfg.max_leaf_size = 1;
  const Bvh bvh = Bvh::build(prims, cfg);
  EXPECT_EQ(bvh.config().max_depth, Bvh::depth_limit);
  // Reaching the limit shows the input would go deeper; staying within it keeps walks in the stack.
  EXPECT_EQ(bvh.stats().max_depth, Bvh::depth_limit);
  expect_object_queries_match(bvh, prims, 11u, 20);
}

TEST(DepthLimits, BvhKeepsAShallowerRequest) {
  const auto prims = exponential_sequence(2000);
  BvhConfig cfg;
  cfg.max_depth = 20;
  cfg.max_leaf_size = 1;
  const Bvh bvh = Bvh::build(prims, cfg);
  EXPECT_EQ(bvh.config().max_depth, 20u);
  EXPECT_EQ(bvh.stats().max_depth, 20u);
  expect_object_queries_match(bvh, prims, 12u, 10);
}

TEST(DepthLimits, BspClampsMaxDepthInPlainMode) {
  for (const auto& prims : {exponential_sequence(2000), row_of_boxes(400)}) {
    BspConfig cfg;
    cfg.max_depth = deep;
    cfg.max_leaf_size = 1;
    cfg.balance_weight = 0.0f;  // any plane that splits nothing is free: peels boxes off one by one
    const Bsp bsp = Bsp::build(prims, cfg);
    EXPECT_EQ(bsp.stats().max_depth, Bsp::depth_limit) << prims.size();
    expect_object_queries_match(bsp, prims, 13u, 20);
  }
}

TEST(DepthLimits, KdTreeClampsMaxDepthOnAnExponentialSequence) {
  const auto prims = exponential_sequence(2000);
  KdTreeConfig cfg;
  cfg.max_depth = deep;
  cfg.max_leaf_size = 1;
  const KdTree tree = KdTree::build(prims, cfg);
  EXPECT_EQ(tree.stats().max_depth, KdTree::depth_limit);
  expect_object_queries_match(tree, prims, 14u, 20);
}

}  // namespace
}  // namespace cullkit
