// Loose octree and quadtree: queries equal brute force over the live objects after random
// inserts, removes and moves; placement depth follows object size; bad input.
#include <cullkit/spatial/loose_octree.hpp>
#include <cullkit/spatial/loose_quadtree.hpp>

#include "spatial_test_support.hpp"
#include "test_data.hpp"

#include <limits>

namespace {

using namespace cullkit;
using cullkit::test::expect_object_queries_match;
using cullkit::test::random_boxes;

static_assert(SpatialIndex<LooseOctree>);
static_assert(SpatialIndex<LooseQuadtree>);

template <class T>
class LooseTrees : public ::testing::Test {};
using Trees = ::testing::Types<LooseOctree, LooseQuadtree>;
TYPED_TEST_SUITE(LooseTrees, Trees);

TYPED_TEST(LooseTrees, BuiltTreeQueriesEqualBruteForce) {
  const std::size_t n = 4000 / static_cast<std::size_t>(cullkit::test::sanitizer_divisor());
  const auto prims = random_boxes(n, 21);
  const TypeParam tree = TypeParam::build(prims);
  EXPECT_EQ(tree.size(), n);
  EXPECT_TRUE(tree.check_invariants());
  expect_object_queries_match(tree, prims, 3, 40);
}

TYPED_TEST(LooseTrees, RandomInsertsRemovesAndMovesStayExact) {
  const std::size_t n = 3000 / static_cast<std::size_t>(cullkit::test::sanitizer_divisor());
  auto pool = random_boxes(n * 2, 99);
  LooseTreeConfig cfg;
  cfg.world = Aabb{glm::vec3(-100.0f), glm::vec3(100.0f)};
  cfg.leaf_capacity = 4;
  TypeParam tree(cfg);
  std::vector<ObjectHandle> handles;
  std::vector<BoxPrimitive> live;  // parallel to handles
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> step(-15.0f, 15.0f);
  std::size_t next = 0;
  for (int round = 0; round < 8; ++round) {
    // Insert a batch.
    for (std::size_t k = 0; k < n / 4 && next < pool.size(); ++k, ++next) {
      ObjectHandle h;
      ASSERT_EQ(tree.insert(pool[next].id, pool[next].bounds, h), UpdateStatus::ok);
      handles.push_back(h);
      live.push_back(pool[next]);
    }
    // Remove some at random.
    for (std::size_t k = 0; k < n / 10 && !handles.empty(); ++k) {
      const std::size_t i = std::uniform_int_distribution<std::size_t>(0, handles.size() - 1)(rng);
      ASSERT_EQ(tree.remove(handles[i]), UpdateStatus::ok);
      EXPECT_EQ(tree.remove(handles[i]), UpdateStatus::invalid_handle);
      handles[i] = handles.back();
      handles.pop_back();
      live[i] = live.back();
      live.pop_back();
    }
    // Move 10% (some far outside the world: they go to the overflow list and come back).
    for (std::size_t k = 0; k < handles.size() / 10; ++k) {
      const std::size_t i = std::uniform_int_distribution<std::size_t>(0, handles.size() - 1)(rng);
      glm::vec3 d(step(rng), step(rng), step(rng));
      if (k % 17 == 0) d *= 20.0f;
      live[i].bounds.min += d;
      live[i].bounds.max += d;
      ASSERT_EQ(tree.move(handles[i], live[i].bounds), UpdateStatus::ok);
    }
    ASSERT_EQ(tree.size(), live.size());
    ASSERT_TRUE(tree.check_invariants()) << "round " << round;
    expect_object_queries_match(tree, live, 40u + static_cast<std::uint32_t>(round), 8);
  }
}

// Objects sweeping across the world: emptied subtrees are released and their nodes reused, so
// the node array stops growing, and the live node count follows where the objects are now.
TYPED_TEST(LooseTrees, EmptiedSubtreesAreReleasedAndReused) {
  LooseTreeConfig cfg;
  cfg.world = Aabb{glm::vec3(-100.0f), glm::vec3(100.0f)};
  cfg.leaf_capacity = 2;
  TypeParam tree(cfg);
  const std::size_t n = 2000 / static_cast<std::size_t>(cullkit::test::sanitizer_divisor());
  // A tight cluster of small boxes in one corner, then shifted corner to corner.
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> jitter(0.0f, 20.0f);
  std::vector<BoxPrimitive> live(n);
  std::vector<ObjectHandle> handles(n);
  const glm::vec3 corners[4] = {glm::vec3(-90.0f, -90.0f, -90.0f), glm::vec3(70.0f, -90.0f, 70.0f),
                                glm::vec3(-90.0f, 70.0f, 70.0f), glm::vec3(70.0f, 70.0f, -90.0f)};
  for (std::size_t i = 0; i < n; ++i) {
    const glm::vec3 c = corners[0] + glm::vec3(jitter(rng), jitter(rng), jitter(rng));
    live[i] = BoxPrimitive{static_cast<PrimitiveId>(i), Aabb{c - glm::vec3(0.3f), c + glm::vec3(0.3f)}};
    ASSERT_EQ(tree.insert(live[i].id, live[i].bounds, handles[i]), UpdateStatus::ok);
  }
  // Objects that stay put all over the world, so the query checks see both kinds.
  std::vector<BoxPrimitive> all = live;
  for (const BoxPrimitive& p : random_boxes(300, 4)) {
    ObjectHandle h;
    all.push_back(BoxPrimitive{static_cast<PrimitiveId>(n + p.id), p.bounds});
    ASSERT_EQ(tree.insert(all.back().id, all.back().bounds, h), UpdateStatus::ok);
  }
  const std::size_t clustered_nodes = tree.live_nodes();
  ASSERT_GT(clustered_nodes, 100u);  // the cluster really subdivided its corner
  std::size_t allocated_after_second_lap = 0;
  for (int lap = 0; lap < 3; ++lap) {
    for (int corner = 1; corner <= 4; ++corner) {
      const glm::vec3 d = corners[corner % 4] - corners[(corner - 1) % 4];
      for (std::size_t i = 0; i < n; ++i) {
        live[i].bounds.min += d;
        live[i].bounds.max += d;
        ASSERT_EQ(tree.move(handles[i], live[i].bounds), UpdateStatus::ok);
        all[i] = live[i];
      }
      ASSERT_TRUE(tree.check_invariants()) << "lap " << lap << " corner " << corner;
      // Only the occupied corner is subdivided: the old corner's nodes went back to the pool.
      EXPECT_LT(tree.live_nodes(), clustered_nodes * 2) << "lap " << lap << " corner " << corner;
      EXPECT_EQ(tree.stats().nodes, tree.live_nodes());
    }
    // Lap 0 starts from the insertion-built layout; from lap 1 on every lap is the same.
    if (lap == 1) allocated_after_second_lap = tree.allocated_nodes();
    expect_object_queries_match(tree, all, 70u + static_cast<std::uint32_t>(lap), 10);
  }
  // Warm: a lap that repeats an earlier one reuses released blocks and allocates no node.
  EXPECT_EQ(tree.allocated_nodes(), allocated_after_second_lap);
  EXPECT_LT(tree.allocated_nodes(), clustered_nodes * 3);
  // Removing everything leaves the root alone.
  for (ObjectHandle h = 0; h < all.size(); ++h) ASSERT_EQ(tree.remove(h), UpdateStatus::ok);
  EXPECT_TRUE(tree.check_invariants());
  EXPECT_EQ(tree.live_nodes(), 1u);
  EXPECT_EQ(tree.stats().leaves, 1u);
}

TYPED_TEST(LooseTrees, ObjectsLiveAtTheDepthTheirSizeCallsFor) {
  LooseTreeConfig cfg;
  cfg.world = Aabb{glm::vec3(0.0f), glm::vec3(1024.0f)};
  cfg.max_depth = 8;
  cfg.leaf_capacity = 0;  // eager: straight to the size depth
  TypeParam tree(cfg);
  LooseTreeConfig lazy_cfg = cfg;
  lazy_cfg.leaf_capacity = 2;
  TypeParam lazy(lazy_cfg);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> pos(50.0f, 970.0f);
  // Many objects of one size: with capacity 1 they sink to the level where size <= cell edge.
  for (int i = 0; i < 400; ++i) {
    const glm::vec3 c(pos(rng), pos(rng), pos(rng));
    ObjectHandle h;
    ASSERT_EQ(tree.insert(static_cast<PrimitiveId>(i), Aabb{c - glm::vec3(7.0f), c + glm::vec3(7.0f)}, h),
              UpdateStatus::ok);
    ASSERT_EQ(lazy.insert(static_cast<PrimitiveId>(i), Aabb{c - glm::vec3(7.0f), c + glm::vec3(7.0f)}, h),
              UpdateStatus::ok);
  }
  // Edge 14 fits cells of edge >= 14 (looseness 2): 1024/64 = 16 -> depth 6, never deeper.
  std::size_t lazy_shallower = 0;
  for (ObjectHandle h = 0; h < 400; ++h) {
    EXPECT_EQ(tree.depth_of(h), 6u);
    EXPECT_LE(lazy.depth_of(h), 6u);
    lazy_shallower += lazy.depth_of(h) < 6u ? 1 : 0;
  }
  EXPECT_GT(lazy_shallower, 0u) << "lazy subdivision keeps sparse regions shallow";
  EXPECT_LT(lazy.stats().nodes, tree.stats().nodes);
  EXPECT_TRUE(lazy.check_invariants());
  // A huge object stays at the root; a point may go to max depth.
  ObjectHandle big, point;
  ASSERT_EQ(tree.insert(1000, Aabb{glm::vec3(10.0f), glm::vec3(900.0f)}, big), UpdateStatus::ok);
  EXPECT_EQ(tree.depth_of(big), 0u);
  ASSERT_EQ(tree.insert(1001, Aabb{glm::vec3(333.0f), glm::vec3(333.0f)}, point), UpdateStatus::ok);
  EXPECT_LE(tree.depth_of(point), 8u);
  EXPECT_TRUE(tree.check_invariants());
  const IndexStats s = tree.stats();
  EXPECT_EQ(s.primitives, 402u);
  EXPECT_GE(s.max_depth, 6u);
  EXPECT_GT(s.nodes, s.leaves);
  EXPECT_GT(s.bytes, 0u);
}

TYPED_TEST(LooseTrees, BadInput) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  LooseTreeConfig cfg;
  cfg.world = Aabb{glm::vec3(-10.0f), glm::vec3(10.0f)};
  TypeParam tree(cfg);
  ObjectHandle h = 0;
  EXPECT_EQ(tree.insert(1, Aabb{glm::vec3(nan), glm::vec3(1.0f)}, h), UpdateStatus::invalid_bounds);
  EXPECT_EQ(tree.insert(1, Aabb{glm::vec3(0.0f), glm::vec3(inf)}, h), UpdateStatus::invalid_bounds);
  EXPECT_EQ(tree.insert(1, Aabb{glm::vec3(1.0f), glm::vec3(0.0f)}, h), UpdateStatus::invalid_bounds);
  EXPECT_EQ(tree.size(), 0u);
  EXPECT_EQ(tree.move(12345, Aabb{glm::vec3(0.0f), glm::vec3(1.0f)}), UpdateStatus::invalid_handle);
  ASSERT_EQ(tree.insert(1, Aabb{glm::vec3(0.0f), glm::vec3(1.0f)}, h), UpdateStatus::ok);
  EXPECT_EQ(tree.move(h, Aabb{glm::vec3(nan), glm::vec3(1.0f)}), UpdateStatus::invalid_bounds);
  // Bad configuration and bad build input throw with a message.
  LooseTreeConfig bad = cfg;
  bad.looseness = 0.5f;
  EXPECT_THROW(TypeParam{bad}, SpatialBuildError);
  bad = cfg;
  bad.max_depth = 40;
  EXPECT_THROW(TypeParam{bad}, SpatialBuildError);
  bad = cfg;
  bad.world = Aabb{};
  EXPECT_THROW(TypeParam{bad}, SpatialBuildError);
  auto prims = random_boxes(10, 2);
  prims[6].bounds.min.z = nan;
  EXPECT_THROW((void)TypeParam::build(prims), SpatialBuildError);
  // Empty, one primitive, all at one point, extreme coordinates.
  const TypeParam empty = TypeParam::build(std::span<const BoxPrimitive>{});
  expect_object_queries_match(empty, std::span<const BoxPrimitive>{}, 1, 3);
  const std::vector<BoxPrimitive> one = {{5, Aabb{glm::vec3(2.0f), glm::vec3(3.0f)}}};
  expect_object_queries_match(TypeParam::build(one), one, 2, 20);
  std::vector<BoxPrimitive> same(300, BoxPrimitive{0, Aabb{glm::vec3(1.0f), glm::vec3(1.0f)}});
  for (std::size_t i = 0; i < same.size(); ++i) same[i].id = static_cast<PrimitiveId>(i);
  const TypeParam point = TypeParam::build(same);
  EXPECT_TRUE(point.check_invariants());
  QueryScratch scratch;
  EXPECT_EQ(cullkit::test::index_overlap(point, Aabb{glm::vec3(0.0f), glm::vec3(2.0f)}, scratch).size(),
            300u);
  auto far = random_boxes(1000, 4);
  for (BoxPrimitive& p : far) {
    p.bounds.min += glm::vec3(1e7f);
    p.bounds.max += glm::vec3(1e7f);
  }
  const TypeParam far_tree = TypeParam::build(far);
  EXPECT_TRUE(far_tree.check_invariants());
  std::mt19937 rng(8);
  for (int q = 0; q < 20; ++q) {
    Aabb box = cullkit::test::random_query_box(rng);
    box.min += glm::vec3(1e7f);
    box.max += glm::vec3(1e7f);
    EXPECT_EQ(cullkit::test::index_overlap(far_tree, box, scratch), cullkit::test::brute_overlap(box, far));
  }
}

}  // namespace
