// BVH (AABB, sphere and OBB nodes): object queries equal brute force, also after refits and
// rebuilds; thread-count independence; statistics; bad input.
#include <cullkit/spatial/build_error.hpp>
#include <cullkit/spatial/bvh.hpp>

#include "spatial_test_support.hpp"
#include "test_data.hpp"

#include <tbb/global_control.h>

#include <cstring>
#include <limits>

namespace {

using namespace cullkit;
using cullkit::test::expect_object_queries_match;
using cullkit::test::random_boxes;

static_assert(SpatialIndex<Bvh>);

template <class T>
class BvhVariants : public ::testing::Test {};
using Variants = ::testing::Types<Bvh, BvhSphere, BvhObb>;
TYPED_TEST_SUITE(BvhVariants, Variants);

TYPED_TEST(BvhVariants, ObjectQueriesEqualBruteForce) {
  const std::size_t n = 4000 / static_cast<std::size_t>(cullkit::test::sanitizer_divisor());
  const auto prims = random_boxes(n, 42);
  const TypeParam bvh = TypeParam::build(prims);
  ASSERT_EQ(bvh.size(), n);
  expect_object_queries_match(bvh, prims, 7, 40);
}

TYPED_TEST(BvhVariants, QueriesStayExactAfterRefitAndRebuild) {
  const std::size_t n = 2000 / static_cast<std::size_t>(cullkit::test::sanitizer_divisor());
  auto prims = random_boxes(n, 5);
  TypeParam bvh = TypeParam::build(prims);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> step(-20.0f, 20.0f);
  bool rebuilt = false;
  for (int frame = 0; frame < 6; ++frame) {
    for (std::size_t i = 0; i < n; i += 3) {  // move a third of the objects far
      const glm::vec3 d(step(rng), step(rng), step(rng));
      prims[i].bounds.min += d * static_cast<float>(frame + 1);
      prims[i].bounds.max += d * static_cast<float>(frame + 1);
    }
    std::vector<Aabb> bounds(n);
    for (std::size_t i = 0; i < n; ++i) bounds[i] = prims[i].bounds;
    rebuilt |= bvh.update(bounds) == BvhUpdate::rebuilt;
    expect_object_queries_match(bvh, prims, 100u + static_cast<std::uint32_t>(frame), 10);
  }
  EXPECT_TRUE(rebuilt) << "moving a third of the objects far must degrade the SAH past the threshold";
  // After a rebuild the cost is back to the built cost.
  bvh.rebuild();
  EXPECT_DOUBLE_EQ(bvh.sah_cost(), bvh.built_sah_cost());
}

TEST(Bvh, RefitIncreasesSahAndRejectsBadInput) {
  auto prims = random_boxes(1000, 9);
  Bvh bvh = Bvh::build(prims);
  const double built = bvh.sah_cost();
  std::vector<Aabb> bounds(prims.size());
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> pos(-100.0f, 100.0f);
  for (std::size_t i = 0; i < prims.size(); ++i) {  // scramble: every object somewhere else
    const glm::vec3 c(pos(rng), pos(rng), pos(rng));
    bounds[i] = Aabb{c - prims[i].bounds.half_extents(), c + prims[i].bounds.half_extents()};
  }
  ASSERT_TRUE(bvh.refit(bounds));
  EXPECT_GT(bvh.sah_cost(), 1.5 * built);
  bounds[3].min.x = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(bvh.refit(bounds));
  bounds.pop_back();
  EXPECT_FALSE(bvh.refit(bounds));
}

TEST(Bvh, StructureIsIndependentOfThreadCount) {
  const auto prims = random_boxes(200000 / static_cast<std::size_t>(cullkit::test::sanitizer_divisor()), 77);
  auto build_with = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(threads));
    return Bvh::build(prims);
  };
  const Bvh one = build_with(1);
  const Bvh two = build_with(2);
  ASSERT_EQ(one.nodes().size(), two.nodes().size());
  EXPECT_EQ(std::memcmp(one.nodes().data(), two.nodes().data(), one.nodes().size_bytes()), 0);
  ASSERT_EQ(one.leaf_ids().size(), two.leaf_ids().size());
  EXPECT_TRUE(std::equal(one.leaf_ids().begin(), one.leaf_ids().end(), two.leaf_ids().begin()));
}

TEST(Bvh, StatisticsDescribeTheTree) {
  const auto prims = random_boxes(10000, 1);
  const Bvh bvh = Bvh::build(prims);
  const IndexStats s = bvh.stats();
  EXPECT_EQ(s.primitives, 10000u);
  EXPECT_EQ(s.nodes, 2 * s.leaves - 1);
  EXPECT_EQ(s.references, 10000u);
  EXPECT_DOUBLE_EQ(s.references_per_primitive, 1.0);
  EXPECT_GE(s.max_depth, 12u);  // at least log2(10000 / 4)
  EXPECT_LE(s.max_depth, 60u);
  EXPECT_GT(s.bytes, 10000u * (sizeof(Aabb) + sizeof(PrimitiveId)));
  EXPECT_GT(s.sah_cost, 1.0);
  std::size_t in_leaves = 0;
  for (const BvhNode& node : bvh.nodes()) {
    in_leaves += node.count;
    if (node.count > 0) {
      EXPECT_LE(node.count, 4u);
    }
  }
  EXPECT_EQ(in_leaves, 10000u);
}

TEST(Bvh, SphereAndObbNodesEncloseTheirPrimitives) {
  const auto prims = random_boxes(3000, 12);
  const BvhSphere sb = BvhSphere::build(prims);
  const BvhObb ob = BvhObb::build(prims);
  for (std::size_t i = 0; i < sb.nodes().size(); ++i) {
    const BvhNode& n = sb.nodes()[i];
    if (n.count == 0) continue;
    for (std::uint32_t p = n.first; p < n.first + n.count; ++p) {
      for (const glm::vec3& c : corners(sb.leaf_bounds()[p])) {
        EXPECT_LE(glm::length(c - sb.volumes()[i].center), sb.volumes()[i].radius * (1 + 1e-5f));
      }
    }
  }
  for (std::size_t i = 0; i < ob.nodes().size(); ++i) {
    const BvhNode& n = ob.nodes()[i];
    if (n.count == 0) continue;
    for (std::uint32_t p = n.first; p < n.first + n.count; ++p) {
      for (const glm::vec3& c : corners(ob.leaf_bounds()[p])) {
        const Obb& o = ob.volumes()[i];
        const glm::vec3 local = glm::transpose(o.axes) * (c - o.center);
        EXPECT_LE(std::abs(local.x), o.half_extents.x * (1 + 1e-4f) + 1e-4f);
        EXPECT_LE(std::abs(local.y), o.half_extents.y * (1 + 1e-4f) + 1e-4f);
        EXPECT_LE(std::abs(local.z), o.half_extents.z * (1 + 1e-4f) + 1e-4f);
      }
    }
  }
}

TEST(Bvh, BadInput) {
  QueryScratch scratch;
  // Empty: every query is empty.
  const Bvh empty = Bvh::build(std::span<const BoxPrimitive>{});
  EXPECT_EQ(empty.stats().nodes, 0u);
  expect_object_queries_match(empty, std::span<const BoxPrimitive>{}, 1, 3);
  Ray ray;
  EXPECT_FALSE(empty.closest_hit(ray, [](PrimitiveId, const Ray&) { return 0.0f; }).hit());
  // One primitive.
  const std::vector<BoxPrimitive> one = {{7, Aabb{glm::vec3(-1), glm::vec3(1)}}};
  const Bvh single = Bvh::build(one);
  EXPECT_EQ(single.stats().nodes, 1u);
  expect_object_queries_match(single, one, 2, 20);
  // All at one point: builds (median splits), still exact.
  std::vector<BoxPrimitive> same(500, BoxPrimitive{0, Aabb{glm::vec3(3), glm::vec3(3)}});
  for (std::size_t i = 0; i < same.size(); ++i) same[i].id = static_cast<PrimitiveId>(i);
  const Bvh point = Bvh::build(same);
  EXPECT_LE(point.stats().max_depth, 60u);
  std::vector<PrimitiveId> hits;
  point.overlap(
      Aabb{glm::vec3(2), glm::vec3(4)}, [&](PrimitiveId id) { hits.push_back(id); }, scratch);
  EXPECT_EQ(hits.size(), 500u);
  // NaN / Inf bounds are rejected with a message naming the primitive.
  std::vector<BoxPrimitive> bad = random_boxes(10, 3);
  bad[4].bounds.max.y = std::numeric_limits<float>::infinity();
  try {
    (void)Bvh::build(bad);
    FAIL() << "expected SpatialBuildError";
  } catch (const SpatialBuildError& e) {
    EXPECT_NE(std::string(e.what()).find("primitive 4"), std::string::npos) << e.what();
  }
  bad[4].bounds.max.y = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW((void)Bvh::build(bad), SpatialBuildError);
  std::vector<SpherePrimitive> bad_sphere = {{1, Sphere{glm::vec3(0), -2.0f}}};
  EXPECT_THROW((void)Bvh::build(bad_sphere), SpatialBuildError);
}

TEST(Bvh, ExtremeCoordinates) {
  auto prims = random_boxes(2000, 8);
  for (BoxPrimitive& p : prims) {  // move everything 1e7 from the origin
    p.bounds.min += glm::vec3(1e7f, -1e7f, 1e7f);
    p.bounds.max += glm::vec3(1e7f, -1e7f, 1e7f);
  }
  const Bvh bvh = Bvh::build(prims);
  QueryScratch scratch;
  std::mt19937 rng(4);
  for (int q = 0; q < 30; ++q) {
    Aabb box = cullkit::test::random_query_box(rng);
    box.min += glm::vec3(1e7f, -1e7f, 1e7f);
    box.max += glm::vec3(1e7f, -1e7f, 1e7f);
    EXPECT_EQ(cullkit::test::index_overlap(bvh, box, scratch), cullkit::test::brute_overlap(box, prims));
  }
}

}  // namespace
