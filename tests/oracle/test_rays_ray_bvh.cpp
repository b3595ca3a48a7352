// RayBvh (the 4-wide BVH prepare_triangles() builds for a Bvh) against Embree and against the
// scalar reference (Bvh::closest_hit with TriangleIntersector, brute force) on generated triangle
// sets, for several leaf sizes and binary trees with multi-block leaves; degenerate input, rays
// that cannot be traced, ray intervals, malformed trees and concurrent queries.
#include <cullkit/oracle/embree_scene.hpp>
#include <cullkit/oracle/ray_check.hpp>
#include <cullkit/spatial/build_error.hpp>
#include <cullkit/spatial/bvh.hpp>
#include <cullkit/spatial/ray_bvh.hpp>
#include <cullkit/spatial/triangle_rays.hpp>

#include <gtest/gtest.h>

#include <limits>

#include "ray_layout_checks.hpp"
#include "ray_test_meshes.hpp"
#include "test_data.hpp"

namespace {

using namespace cullkit;

const std::size_t divisor = static_cast<std::size_t>(cullkit::test::sanitizer_divisor());

// Closest hits and occlusion of `wide` equal Embree's (issue rules); each hit is one the scalar
// reference test reports at exactly that t, and the reference traversal finds the same t except
// within rounding of a triangle boundary (rare).
void check_against_embree(const RayBvh& wide, const Bvh& bvh, const EmbreeScene& oracle,
                          std::span<const Ray> rays, const std::string& what) {
  const TriangleMeshView mesh{oracle.positions(), oracle.indices()};
  std::size_t mismatches = 0, not_reference_hits = 0, other_t = 0, hits = 0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const RayHit w = wide.closest_hit(rays[i]);
    const OracleHit ref = oracle.intersect(rays[i]);
    hits += ref.hit() ? 1 : 0;
    const HitAgreement agreement = compare_hits(rays[i], ref, w.id, w.t, mesh.positions, mesh.indices);
    if (agreement == HitAgreement::mismatch && ++mismatches <= 3) {
      ADD_FAILURE() << what << " ray " << i << ": RayBvh " << w.id << " t " << w.t << ", Embree "
                    << ref.triangle << " t " << ref.t;
    }
    TriangleIntersector probe{mesh};
    if (w.hit() && probe(w.id, rays[i]) != w.t) ++not_reference_hits;
    TriangleIntersector scalar{mesh};
    other_t += bvh.closest_hit(rays[i], scalar).t != w.t ? 1 : 0;
    if (agreement == HitAgreement::same) {
      EXPECT_EQ(wide.any_hit(rays[i]), oracle.occluded(rays[i])) << what << " any_hit ray " << i;
    }
  }
  EXPECT_EQ(mismatches, 0u) << what;
  EXPECT_EQ(not_reference_hits, 0u) << what;
  EXPECT_LE(other_t, rays.size() / 100 + 1) << what;
  EXPECT_GT(hits, rays.size() / 4) << what << ": the ray mix must hit the geometry often";
}

void check_set(const cullkit::test::TriangleSet& set, std::size_t ray_count, std::uint64_t seed) {
  SCOPED_TRACE(set.name);
  const EmbreeScene oracle = EmbreeScene::from_triangles(set.positions, set.indices);
  const TriangleMeshView mesh{oracle.positions(), oracle.indices()};
  const std::vector<Ray> rays = make_ray_mix(set.positions, set.indices, ray_count, seed);
  BvhConfig big_leaves;
  big_leaves.max_leaf_size = 16;  // binary leaves of up to 16 triangles: multi-block leaves
  for (const BvhConfig& bvh_config : {BvhConfig{}, big_leaves}) {
    const Bvh bvh = Bvh::build(mesh, bvh_config);
    for (std::uint32_t leaf : {1u, 4u, 16u, 64u}) {
      const RayBvh wide = RayBvh::build(bvh, mesh, RayBvhConfig{leaf});
      EXPECT_GT(wide.node_count(), 0u);
      EXPECT_GE(wide.block_count() * 4, mesh.triangle_count());
      EXPECT_GE(wide.depth(), 1u);
      check_against_embree(wide, bvh, oracle, rays,
                           set.name + " leaf " + std::to_string(leaf) + " binary leaf " +
                               std::to_string(bvh_config.max_leaf_size));
    }
  }
}

constexpr std::size_t total_rays = 40000;

TEST(RayBvhVsEmbree, GeneratedSets) {
  check_set(cullkit::test::heightfield(48, 1), total_rays / 4 / divisor, 11);
  check_set(cullkit::test::triangle_soup(2000, 2), total_rays / 4 / divisor, 12);
  check_set(cullkit::test::box_city(200, 3), total_rays / 4 / divisor, 13);
  check_set(cullkit::test::axis_grid(30), total_rays / 4 / divisor, 14);
}

// No triangle is lost by the collapse: a ray aimed at each triangle's centroid along its normal
// hits something no farther than that triangle.
TEST(RayBvh, EveryTriangleIsReachable) {
  const auto set = cullkit::test::triangle_soup(3000, 4);
  const TriangleMeshView mesh{set.positions, set.indices};
  const Bvh bvh = Bvh::build(mesh);
  const RayBvh wide = prepare_triangles(bvh, mesh);
  std::size_t reached = 0;
  for (std::uint32_t t = 0; t < mesh.triangle_count(); ++t) {
    const glm::vec3 a = set.positions[set.indices[3 * t]], b = set.positions[set.indices[3 * t + 1]],
                    c = set.positions[set.indices[3 * t + 2]];
    const glm::vec3 n = glm::cross(b - a, c - a);
    if (!(glm::length(n) > 1e-6f)) continue;
    const glm::vec3 centroid = (a + b + c) / 3.0f;
    const Ray ray{centroid + glm::normalize(n) * 50.0f, -glm::normalize(n)};
    TriangleIntersector probe{mesh};
    const float own = probe(t, ray);
    if (!(own < std::numeric_limits<float>::infinity())) continue;
    const RayHit h = closest_triangle_hit(bvh, wide, ray);
    ASSERT_TRUE(h.hit()) << "triangle " << t;
    EXPECT_LE(h.t, own) << "triangle " << t;
    EXPECT_TRUE(any_triangle_hit(bvh, wide, ray));
    ++reached;
  }
  EXPECT_GT(reached, mesh.triangle_count() * 9 / 10);
}

// Far from the origin (1e7): tests/oracle/test_rays_indices.cpp (RaysVsBruteForce) checks the
// RayBvh beside the other indices.

TEST(RayBvh, DegenerateInputAndRays) {
  // Empty: default-constructed and built from an empty BVH.
  const TriangleMeshView empty{};
  const RayBvh none = prepare_triangles(Bvh::build(empty), empty);
  EXPECT_EQ(none.node_count(), 0u);
  EXPECT_FALSE(none.closest_hit(Ray{}).hit());
  EXPECT_FALSE(none.any_hit(Ray{}));
  EXPECT_FALSE(RayBvh{}.closest_hit(Ray{}).hit());

  // One triangle (the root is a leaf): hit, interval clipping, untraceable rays.
  const cullkit::test::OneTriangle one;
  const RayBvh wide = prepare_triangles(Bvh::build(one.mesh()), one.mesh());
  EXPECT_EQ(wide.node_count(), 1u);
  EXPECT_EQ(wide.leaf_count(), 1u);
  cullkit::test::expect_one_triangle_behaviour(wide);
  cullkit::test::expect_point_triangles_never_hit<Bvh>();
}

TEST(RayBvh, MalformedTreesAreRejectedAndBadIndicesNeverHit) {
  const std::vector<glm::vec3> tri = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const std::vector<std::uint32_t> idx = {0, 1, 2};
  const TriangleMeshView one{tri, idx};
  const std::vector<PrimitiveId> ids = {0};
  // An inner node whose right child is out of range, and a leaf past the leaf ids.
  std::vector<BvhNode> inner_bad(1);
  inner_bad[0].first = 7;
  EXPECT_THROW((void)RayBvh::build(inner_bad, ids, one), SpatialBuildError);
  std::vector<BvhNode> leaf_bad(1);
  leaf_bad[0].first = 0;
  leaf_bad[0].count = 2;
  EXPECT_THROW((void)RayBvh::build(leaf_bad, ids, one), SpatialBuildError);
  // A leaf naming a triangle past the mesh, or a vertex past the positions: NaN, never hit.
  std::vector<BvhNode> leaf(1);
  leaf[0].box = Aabb{glm::vec3(-1.0f), glm::vec3(2.0f)};
  leaf[0].count = 1;
  const std::vector<PrimitiveId> past = {5};
  const Ray ray{{0.25f, 0.25f, 2.0f}, {0.0f, 0.0f, -1.0f}};
  EXPECT_FALSE(RayBvh::build(leaf, past, one).closest_hit(ray).hit());
  const std::vector<std::uint32_t> bad_vertex = {0, 1, 9};
  EXPECT_FALSE(RayBvh::build(leaf, ids, TriangleMeshView{tri, bad_vertex}).closest_hit(ray).hit());
  EXPECT_TRUE(RayBvh::build(leaf, ids, one).closest_hit(ray).hit());
}

TEST(RayBvh, ConcurrentQueriesAgree) {
  const auto set = cullkit::test::box_city(150, 8);
  const TriangleMeshView mesh{set.positions, set.indices};
  const Bvh bvh = Bvh::build(mesh);
  const RayBvh wide = prepare_triangles(bvh, mesh);
  const std::vector<Ray> rays = make_ray_mix(set.positions, set.indices, 4000 / divisor, 9);
  cullkit::test::expect_concurrent_queries_agree(wide, rays);
  cullkit::test::expect_concurrent_batches_agree(wide, rays);
}

// closest_hits()/any_hits() in every mode equal closest_hit()/any_hit() ray for ray: on the
// generated sets (leaves of 1 and of 16 triangles), with untraceable rays mixed in, on a root
// leaf and on an empty layout.
TEST(RayBvh, BatchesEqualSingleRays) {
  cullkit::test::for_each_batch_set(
      3001 / divisor, [](const TriangleMeshView& mesh, std::span<const Ray> rays) {
        const Bvh bvh = Bvh::build(mesh);
        for (const std::uint32_t leaf : {1u, 16u}) {
          cullkit::test::expect_batches_equal_single_rays(RayBvh::build(bvh, mesh, RayBvhConfig{leaf}), rays);
        }
      });
  const cullkit::test::OneTriangle one;
  const RayBvh root_leaf = prepare_triangles(Bvh::build(one.mesh()), one.mesh());
  cullkit::test::expect_root_leaf_and_empty_batches(root_leaf);
}

}  // namespace
