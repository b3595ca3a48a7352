// KD-tree and BSP: object queries equal brute force (each id once despite straddling
// references), statistics, BSP point location and painter's order checked by ray casting,
// bad input.
#include <cullkit/spatial/bsp.hpp>
#include <cullkit/spatial/build_error.hpp>
#include <cullkit/spatial/kd_tree.hpp>

#include "spatial_test_support.hpp"
#include "test_data.hpp"

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <cstring>
#include <limits>

namespace {

using namespace cullkit;
using cullkit::test::expect_object_queries_match;
using cullkit::test::random_boxes;

static_assert(SpatialIndex<KdTree>);
static_assert(SpatialIndex<Bsp>);

TEST(KdTree, ObjectQueriesEqualBruteForce) {
  const auto prims = random_boxes(3000 / static_cast<std::size_t>(cullkit::test::sanitizer_divisor()), 31);
  const KdTree sah = KdTree::build(prims);
  expect_object_queries_match(sah, prims, 4, 30);
  KdTreeConfig median;
  median.split = KdSplit::median;
  expect_object_queries_match(KdTree::build(prims, median), prims, 5, 30);
  const IndexStats s = sah.stats();
  EXPECT_EQ(s.primitives, prims.size());
  EXPECT_GE(s.references, prims.size());
  EXPECT_GT(s.references_per_primitive, 1.0) << "big boxes straddle splits";
  EXPECT_EQ(s.nodes, 2 * s.leaves - 1);
  EXPECT_GT(s.max_depth, 5u);
  EXPECT_GT(s.sah_cost, 0.0);
}

// A scene-sized primitive (a city's ground) stays resident at inner nodes; frustum and overlap
// queries (the latter prune with content boxes clipped to the cells) must still find every small
// box and the ground, and only them.
// The automatic depth limit (4 + bit_width(n)) bounds the tree, an explicit one is honoured, and
// nothing exceeds the traversal stacks' bound; queries stay exact at every depth.
TEST(KdTree, DepthLimitIsAutomaticExplicitAndCapped) {
  EXPECT_EQ(KdTree::resolved_depth(0, 0), 4u);
  EXPECT_EQ(KdTree::resolved_depth(0, 58772), 20u);     // bit_width(58772) = 16
  EXPECT_EQ(KdTree::resolved_depth(0, 1040000), 24u);   // bit_width = 20
  EXPECT_EQ(KdTree::resolved_depth(12, 1040000), 12u);  // explicit
  EXPECT_EQ(KdTree::resolved_depth(1000, 10), KdTree::depth_limit);
  const auto prims = random_boxes(3000 / static_cast<std::size_t>(cullkit::test::sanitizer_divisor()), 32);
  for (const std::uint32_t requested : {0u, 3u, 1000u}) {
    KdTreeConfig cfg;
    cfg.max_depth = requested;
    const KdTree tree = KdTree::build(prims, cfg);
    EXPECT_LE(tree.stats().max_depth, KdTree::resolved_depth(requested, prims.size())) << requested;
    expect_object_queries_match(tree, prims, 6u + requested, 10);
  }
  KdTreeConfig shallow;
  shallow.max_depth = 3;
  EXPECT_EQ(KdTree::build(prims, shallow).stats().max_depth, 3u) << "SAH wants deeper than 3 here";
}

TEST(KdTree, ObjectQueriesWithASceneSizedPrimitiveEqualBruteForce) {
  auto prims = random_boxes(3000 / static_cast<std::size_t>(cullkit::test::sanitizer_divisor()), 33);
  prims.push_back({static_cast<PrimitiveId>(prims.size()),
                   Aabb{glm::vec3(-200.0f, -1.0f, -200.0f), glm::vec3(200.0f, 0.0f, 200.0f)}});
  const KdTree kd = KdTree::build(prims);
  expect_object_queries_match(kd, prims, 6, 60);
  KdTreeConfig clip;
  clip.clip_triangles = true;
  expect_object_queries_match(KdTree::build(prims, clip), prims, 7, 60);
}

// Triangles scattered through the random boxes (one per box, corners of the box).
struct RandomTriangles {
  std::vector<glm::vec3> positions;
  std::vector<std::uint32_t> indices;
  explicit RandomTriangles(std::span<const BoxPrimitive> boxes) {
    for (const BoxPrimitive& b : boxes) {
      const auto base = static_cast<std::uint32_t>(positions.size());
      positions.push_back(b.bounds.min);
      positions.push_back(glm::vec3(b.bounds.max.x, b.bounds.min.y, b.bounds.max.z));
      positions.push_back(glm::vec3(b.bounds.min.x, b.bounds.max.y, b.bounds.max.z));
      indices.insert(indices.end(), {base, base + 1, base + 2});
    }
  }
  TriangleMeshView view() const { return TriangleMeshView{positions, indices}; }
};

using cullkit::test::build_with_threads;
using cullkit::test::same_bytes;

void expect_same_kd(const KdTree& a, const KdTree& b, const char* what) {
  EXPECT_GT(a.nodes().size(), 1000u) << what;
  EXPECT_TRUE(same_bytes(a.nodes(), b.nodes())) << what << ": nodes differ";
  EXPECT_TRUE(same_bytes(a.references(), b.references())) << what << ": references differ";
  EXPECT_TRUE(same_bytes(a.resident(), b.resident())) << what << ": resident primitives differ";
  EXPECT_TRUE(same_bytes(a.resident_first(), b.resident_first())) << what << ": resident offsets differ";
}

TEST(KdTree, StructureIsIndependentOfThreadCount) {
  auto prims = random_boxes(100000 / static_cast<std::size_t>(cullkit::test::sanitizer_divisor()), 41);
  prims.push_back({7, Aabb{glm::vec3(-200.0f, -1.0f, -200.0f), glm::vec3(200.0f, 0.0f, 200.0f)}});
  const RandomTriangles tris(std::span<const BoxPrimitive>(prims).first(prims.size() / 2));
  KdTreeConfig median;
  median.split = KdSplit::median;
  KdTreeConfig clip;
  clip.clip_triangles = true;
  for (int threads : {2, 8}) {
    SCOPED_TRACE(threads);
    expect_same_kd(build_with_threads(1, [&] { return KdTree::build(prims); }),
                   build_with_threads(threads, [&] { return KdTree::build(prims); }), "sah boxes");
    expect_same_kd(build_with_threads(1, [&] { return KdTree::build(prims, median); }),
                   build_with_threads(threads, [&] { return KdTree::build(prims, median); }), "median boxes");
    expect_same_kd(build_with_threads(1, [&] { return KdTree::build(tris.view()); }),
                   build_with_threads(threads, [&] { return KdTree::build(tris.view()); }), "sah triangles");
    expect_same_kd(build_with_threads(1, [&] { return KdTree::build(tris.view(), clip); }),
                   build_with_threads(threads, [&] { return KdTree::build(tris.view(), clip); }),
                   "clipped triangles");
  }
}

// The ground of a city covers every cell along x and z: it stays resident near the root instead
// of being referenced by every leaf, and the content boxes below leave it out.
TEST(KdTree, SceneSizedPrimitiveStaysResidentNearTheRoot) {
  auto prims = random_boxes(5000, 43);
  const auto ground = static_cast<std::uint32_t>(prims.size());
  prims.push_back({9999999, Aabb{glm::vec3(-200.0f, -1.0f, -200.0f), glm::vec3(200.0f, 0.0f, 200.0f)}});
  const KdTree kd = KdTree::build(prims);
  std::size_t ground_refs = 0;
  for (std::uint32_t r : kd.references()) ground_refs += r == ground ? 1 : 0;
  for (std::uint32_t r : kd.resident()) ground_refs += r == ground ? 1 : 0;
  EXPECT_GE(ground_refs, 1u);
  EXPECT_LE(ground_refs, 8u) << "leaves " << kd.stats().leaves;
  const IndexStats s = kd.stats();
  EXPECT_EQ(s.references, kd.references().size() + kd.resident().size());
  EXPECT_GT(s.leaves, 500u);
  expect_object_queries_match(kd, prims, 8, 40);
}

void expect_same_bsp(const Bsp& a, const Bsp& b, const char* what) {
  EXPECT_GT(a.nodes().size(), 500u) << what;
  EXPECT_TRUE(same_bytes(a.nodes(), b.nodes())) << what << ": nodes differ";
  EXPECT_TRUE(same_bytes(a.references(), b.references())) << what << ": references differ";
  for (std::uint32_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.straddled(i), b.straddled(i)) << what << ": primitive " << i;
  }
}

TEST(Bsp, StructureIsIndependentOfThreadCount) {
  auto prims = random_boxes(40000 / static_cast<std::size_t>(cullkit::test::sanitizer_divisor()), 42);
  prims.push_back({7, Aabb{glm::vec3(-200.0f, -1.0f, -200.0f), glm::vec3(200.0f, 0.0f, 200.0f)}});
  const RandomTriangles tris(prims);
  for (int threads : {2, 8}) {
    SCOPED_TRACE(threads);
    expect_same_bsp(build_with_threads(1, [&] { return Bsp::build(prims); }),
                    build_with_threads(threads, [&] { return Bsp::build(prims); }), "object BSP");
    expect_same_bsp(build_with_threads(1, [&] { return Bsp::build(tris.view()); }),
                    build_with_threads(threads, [&] { return Bsp::build(tris.view()); }), "geometry BSP");
  }
}

// The ground spans every node it meets: it stays at one node near the root rather than being
// duplicated into every leaf (so the subtree content boxes below leave it out), and the queries
// still equal brute force.
TEST(Bsp, SceneSizedPrimitiveStaysAtOneNode) {
  auto prims = random_boxes(4000, 44);
  const auto ground = static_cast<std::uint32_t>(prims.size());
  prims.push_back({9999999, Aabb{glm::vec3(-200.0f, -1.0f, -200.0f), glm::vec3(200.0f, 0.0f, 200.0f)}});
  const Bsp bsp = Bsp::build(prims);
  EXPECT_LE(bsp.reference_count(ground), 2u);
  EXPECT_TRUE(bsp.straddled(ground));
  expect_object_queries_match(bsp, prims, 9, 40);
}

TEST(Bsp, ObjectQueriesEqualBruteForce) {
  const auto prims = random_boxes(2000 / static_cast<std::size_t>(cullkit::test::sanitizer_divisor()), 32);
  const Bsp bsp = Bsp::build(prims);
  expect_object_queries_match(bsp, prims, 6, 30);
  const IndexStats s = bsp.stats();
  EXPECT_EQ(s.primitives, prims.size());
  EXPECT_GT(s.nodes, 100u);
  EXPECT_GE(s.references, prims.size());
}

TEST(Bsp, PointLocationFindsTheCellOnTheRightSideOfEveryPlane) {
  const auto prims = random_boxes(1000, 33);
  const Bsp bsp = Bsp::build(prims);
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> pos(-120.0f, 120.0f);
  for (int i = 0; i < 500; ++i) {
    const glm::vec3 p(pos(rng), pos(rng), pos(rng));
    const NodeIndex leaf = bsp.locate(p);
    ASSERT_NE(leaf, BspNode::none);
    ASSERT_TRUE(bsp.nodes()[leaf].leaf());
    // Walk from the root: every ancestor's plane puts p on the side of the path taken.
    std::uint32_t n = 0;
    while (!bsp.nodes()[n].leaf()) {
      const BspNode& node = bsp.nodes()[n];
      n = node.plane.distance(p - bsp.origin()) >= 0.0f ? node.front : node.back;
    }
    EXPECT_EQ(n, leaf);
  }
}

// Painter's order: for rays from the eye, whenever a ray meets box A before box B (both never
// split by a plane), B must come before A in back-to-front order.
TEST(Bsp, BackToFrontOrderIsCorrectAlongEveryRay) {
  std::vector<BoxPrimitive> prims;
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> jitter(0.5f, 2.0f);
  for (int x = 0; x < 8; ++x) {  // separated boxes in a jittered 8x8x8 lattice
    for (int y = 0; y < 8; ++y) {
      for (int z = 0; z < 8; ++z) {
        const glm::vec3 lo(10.0f * static_cast<float>(x) + jitter(rng),
                           10.0f * static_cast<float>(y) + jitter(rng),
                           10.0f * static_cast<float>(z) + jitter(rng));
        const glm::vec3 hi = lo + glm::vec3(jitter(rng) * 3.0f, jitter(rng) * 3.0f, jitter(rng) * 3.0f);
        prims.push_back({static_cast<PrimitiveId>(prims.size()), Aabb{lo, hi}});
      }
    }
  }
  BspConfig exact;
  exact.max_leaf_size = 1;  // one primitive per cell: the order inside a leaf is storage order
  const Bsp bsp = Bsp::build(prims, exact);
  std::size_t unsplit = 0;
  for (std::uint32_t i = 0; i < prims.size(); ++i) unsplit += bsp.straddled(i) ? 0 : 1;
  EXPECT_GT(unsplit, prims.size() * 8 / 10) << "object-separating planes rarely split objects";
  QueryScratch scratch;
  std::uniform_real_distribution<float> pos(-40.0f, 120.0f);
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::size_t checked_pairs = 0;
  for (int e = 0; e < 20; ++e) {
    const glm::vec3 eye(pos(rng), pos(rng), pos(rng));
    std::vector<int> rank(prims.size(), -1);
    int next = 0;
    bsp.back_to_front(
        eye,
        [&](PrimitiveId id) {
          EXPECT_EQ(rank[id], -1) << "each primitive once";
          rank[id] = next++;
          return true;
        },
        scratch);
    ASSERT_EQ(static_cast<std::size_t>(next), prims.size());
    // Front-to-back is the exact reverse for unsplit primitives.
    struct Collect {
      std::vector<PrimitiveId> order;
      bool enter(NodeIndex, const Aabb&) { return true; }
      bool visit(PrimitiveId id) {
        order.push_back(id);
        return true;
      }
    } ftb;
    bsp.front_to_back(eye, ftb, scratch);
    ASSERT_EQ(ftb.order.size(), prims.size());
    std::uniform_int_distribution<std::size_t> pick(0, prims.size() - 1);
    for (int r = 0; r < 300; ++r) {
      Ray ray;
      ray.origin = eye;
      ray.direction = prims[pick(rng)].bounds.center() + 0.3f * glm::vec3(g(rng), g(rng), g(rng)) - eye;
      std::vector<std::pair<float, PrimitiveId>> along;
      for (const BoxPrimitive& p : prims) {
        RayInterval iv;
        if (!bsp.straddled(p.id) && intersect(ray, p.bounds, iv)) along.push_back({iv.t_near, p.id});
      }
      std::sort(along.begin(), along.end());
      for (std::size_t k = 1; k < along.size(); ++k) {
        EXPECT_LT(rank[along[k].second], rank[along[k - 1].second])
            << "box " << along[k].second << " behind box " << along[k - 1].second << " must be drawn first";
        ++checked_pairs;
      }
    }
  }
  EXPECT_GT(checked_pairs, 1000u);
}

TEST(KdTreeBsp, BadInput) {
  auto prims = random_boxes(20, 3);
  prims[11].bounds.min.x = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW((void)KdTree::build(prims), SpatialBuildError);
  EXPECT_THROW((void)Bsp::build(prims), SpatialBuildError);
  const std::vector<glm::vec3> pos = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const std::vector<std::uint32_t> bad_index = {0, 1, 5};
  EXPECT_THROW((void)KdTree::build(TriangleMeshView{pos, bad_index}), SpatialBuildError);
  EXPECT_THROW((void)Bsp::build(TriangleMeshView{pos, bad_index}), SpatialBuildError);
  const std::vector<glm::vec3> inf_pos = {
      {0, 0, 0}, {std::numeric_limits<float>::infinity(), 0, 0}, {0, 1, 0}};
  const std::vector<std::uint32_t> idx = {0, 1, 2};
  EXPECT_THROW((void)KdTree::build(TriangleMeshView{inf_pos, idx}), SpatialBuildError);
  // Empty, one, all at one point, far away.
  expect_object_queries_match(KdTree::build(std::span<const BoxPrimitive>{}), std::span<const BoxPrimitive>{},
                              1, 2);
  expect_object_queries_match(Bsp::build(std::span<const BoxPrimitive>{}), std::span<const BoxPrimitive>{}, 1,
                              2);
  const std::vector<BoxPrimitive> one = {{3, Aabb{glm::vec3(0.0f), glm::vec3(1.0f)}}};
  expect_object_queries_match(KdTree::build(one), one, 2, 10);
  expect_object_queries_match(Bsp::build(one), one, 2, 10);
  std::vector<BoxPrimitive> same(200, BoxPrimitive{0, Aabb{glm::vec3(4.0f), glm::vec3(4.0f)}});
  for (std::size_t i = 0; i < same.size(); ++i) same[i].id = static_cast<PrimitiveId>(i);
  QueryScratch scratch;
  EXPECT_EQ(cullkit::test::index_overlap(KdTree::build(same), Aabb{glm::vec3(3.0f), glm::vec3(5.0f)}, scratch)
                .size(),
            200u);
  EXPECT_EQ(
      cullkit::test::index_overlap(Bsp::build(same), Aabb{glm::vec3(3.0f), glm::vec3(5.0f)}, scratch).size(),
      200u);
  auto far = random_boxes(800, 6);
  for (BoxPrimitive& p : far) {
    p.bounds.min -= glm::vec3(1e7f);
    p.bounds.max -= glm::vec3(1e7f);
  }
  const KdTree kd = KdTree::build(far);
  const Bsp bsp = Bsp::build(far);
  std::mt19937 rng(3);
  for (int q = 0; q < 20; ++q) {
    Aabb box = cullkit::test::random_query_box(rng);
    box.min -= glm::vec3(1e7f);
    box.max -= glm::vec3(1e7f);
    const auto expected = cullkit::test::brute_overlap(box, far);
    EXPECT_EQ(cullkit::test::index_overlap(kd, box, scratch), expected);
    EXPECT_EQ(cullkit::test::index_overlap(bsp, box, scratch), expected);
  }
}

TEST(SpatialLimits, CountsBeyondThe32BitRangeAreRefused) {
  // The shared limit every builder checks before touching the data.
  EXPECT_EQ(max_index_primitives, 0xfffffffeull);
  std::vector<BoxPrimitive> one(1);
  // A span that claims more primitives than ids can address: refused before any element is read.
  const std::span<const BoxPrimitive> huge(one.data(), static_cast<std::size_t>(max_index_primitives) + 1u);
  EXPECT_THROW((void)KdTree::build(huge), SpatialBuildError);
  EXPECT_THROW((void)Bsp::build(huge), SpatialBuildError);
}

}  // namespace
