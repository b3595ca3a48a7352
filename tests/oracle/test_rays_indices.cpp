// Closest hits of our BVH, KD-tree (with and without split clipping, SAH and median) and BSP
// equal Embree's on generated triangle sets: the seeded ray mix of ray_check.hpp (inside and
// outside origins, grazing edges and vertices, axis-parallel), 100,000 rays in total.
#include <cullkit/oracle/embree_scene.hpp>
#include <cullkit/oracle/ray_check.hpp>
#include <cullkit/spatial/bsp.hpp>
#include <cullkit/spatial/bvh.hpp>
#include <cullkit/spatial/kd_tree.hpp>
#include <cullkit/spatial/ray_bvh.hpp>
#include <cullkit/spatial/ray_kd_tree.hpp>
#include <cullkit/spatial/triangle_intersector.hpp>
#include <cullkit/spatial/triangle_rays.hpp>

#include <gtest/gtest.h>

#include <limits>

#include "ray_test_meshes.hpp"
#include "test_data.hpp"

namespace {

using namespace cullkit;

template <class Index>
std::size_t count_mismatches(const Index& index, const EmbreeScene& oracle, std::span<const Ray> rays,
                             std::size_t& hits, const char* name) {
  std::size_t ties = 0;
  const TriangleMeshView mesh{oracle.positions(), oracle.indices()};
  std::size_t mismatches = 0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    TriangleIntersector isect{mesh};
    const RayHit ours = index.closest_hit(rays[i], isect);
    const OracleHit ref = oracle.intersect(rays[i]);
    hits += ref.hit() ? 1 : 0;
    const HitAgreement agreement = compare_hits(rays[i], ref, ours.id, ours.t, mesh.positions, mesh.indices);
    ties += agreement == HitAgreement::edge_tie ? 1 : 0;
    if (agreement == HitAgreement::mismatch) {
      TriangleIntersector probe{mesh};
      const float t_probe = ref.hit() ? probe(ref.triangle, rays[i]) : -1.0f;
      ADD_FAILURE() << "Embree u " << ref.u << " v " << ref.v << "; our test on Embree's triangle: t "
                    << t_probe;
      if (mismatches < 5) {
        ADD_FAILURE() << name << " ray " << i << " origin (" << rays[i].origin.x << ", " << rays[i].origin.y
                      << ", " << rays[i].origin.z << ") dir (" << rays[i].direction.x << ", "
                      << rays[i].direction.y << ", " << rays[i].direction.z << "): ours id " << ours.id
                      << " t " << ours.t << ", Embree id " << ref.triangle << " t " << ref.t;
      }
      ++mismatches;
    }
    // Any-hit agrees with Embree's occlusion query.
    if (i % 8 == 0) {
      TriangleIntersector any{mesh};
      if (agreement == HitAgreement::same) {
        EXPECT_EQ(index.any_hit(rays[i], any), oracle.occluded(rays[i])) << name << " any_hit ray " << i;
      }
    }
  }
  // Edge ties can only come from grazing rays (a quarter of the mix); on real meshes they are
  // rarer still.
  EXPECT_LE(ties, rays.size() / 4 + 2) << name;
  if (rays.size() > 4000) {
    EXPECT_LE(ties, rays.size() / 50) << name;
  }
  return mismatches;
}

void check_all_indices(const cullkit::test::TriangleSet& set, std::size_t ray_count, std::uint64_t seed) {
  const EmbreeScene oracle = EmbreeScene::from_triangles(set.positions, set.indices);
  const TriangleMeshView mesh{oracle.positions(), oracle.indices()};
  const std::vector<Ray> rays = make_ray_mix(set.positions, set.indices, ray_count, seed);
  std::size_t hits = 0;
  EXPECT_EQ(count_mismatches(Bvh::build(mesh), oracle, rays, hits, "bvh"), 0u) << set.name;
  KdTreeConfig clip;
  clip.clip_triangles = true;
  KdTreeConfig median;
  median.split = KdSplit::median;
  EXPECT_EQ(count_mismatches(KdTree::build(mesh), oracle, rays, hits, "kdtree"), 0u) << set.name;
  EXPECT_EQ(count_mismatches(KdTree::build(mesh, clip), oracle, rays, hits, "kdtree-clip"), 0u) << set.name;
  EXPECT_EQ(count_mismatches(KdTree::build(mesh, median), oracle, rays, hits, "kdtree-median"), 0u)
      << set.name;
  // The BSP tests triangles kept at inner nodes on every visit (slow traversal, docs/spatial.md):
  // under the sanitizers it gets a quarter of the rays so the suite stays within CI time.
  const std::size_t bsp_rays = cullkit::test::sanitizer_divisor() > 1 ? rays.size() / 4 : rays.size();
  EXPECT_EQ(
      count_mismatches(Bsp::build(mesh), oracle, std::span<const Ray>(rays).first(bsp_rays), hits, "bsp"), 0u)
      << set.name;
  EXPECT_GT(hits, rays.size()) << set.name << ": the ray mix must hit the geometry often";
}

// 100,000 rays in total over the generated sets (scaled down under the sanitizers).
constexpr std::size_t total_rays = 100000;
std::size_t share(std::size_t parts) {
  return total_rays / parts / static_cast<std::size_t>(cullkit::test::sanitizer_divisor());
}

TEST(RaysVsEmbree, Heightfield) {
  check_all_indices(cullkit::test::heightfield(64, 1), share(4), 1);
}
TEST(RaysVsEmbree, TriangleSoup) {
  check_all_indices(cullkit::test::triangle_soup(3000, 2), share(4), 2);
}
TEST(RaysVsEmbree, BoxCity) {
  check_all_indices(cullkit::test::box_city(300, 3), share(4), 3);
}
TEST(RaysVsEmbree, AxisAlignedGridWithSharedEdges) {
  check_all_indices(cullkit::test::axis_grid(40), share(4), 4);
}
// 1e7 from the origin float spacing is 1 unit, where Embree itself reports t = 0 for some rays;
// there our indices (and the RayBvh and RayKdTree) are compared with brute force over every
// triangle (same intersector).
TEST(RaysVsBruteForce, FarFromTheOrigin) {
  auto set = cullkit::test::box_city(100, 5);
  for (glm::vec3& p : set.positions) p += glm::vec3(1e7f, -1e7f, 1e7f);
  const TriangleMeshView mesh{set.positions, set.indices};
  const Bvh bvh = Bvh::build(mesh);
  const KdTree kd = KdTree::build(mesh);
  const Bsp bsp = Bsp::build(mesh);
  const RayBvh wide = prepare_triangles(bvh, mesh);
  const KdTree kd_rays = KdTree::build(mesh, KdTreeConfig::for_rays());
  const RayKdTree kd_layout = prepare_triangles(kd_rays, mesh);
  std::size_t hits = 0;
  for (const Ray& r : make_ray_mix(set.positions, set.indices,
                                   2000 / static_cast<std::size_t>(cullkit::test::sanitizer_divisor()), 5)) {
    TriangleIntersector brute{mesh};
    Ray best = r;
    RayHit expected;
    for (std::uint32_t t = 0; t < mesh.triangle_count(); ++t) {
      const float th = brute(t, best);
      if (th >= best.tmin && th <= best.tmax && th < std::numeric_limits<float>::infinity()) {
        best.tmax = th;
        expected = RayHit{t, th};
      }
    }
    // A hit within one float spacing (1 unit at 1e7) of the origin is ill-posed: the origin lies
    // on the surface up to rounding, and whether t ~ 0 counts is arbitrary.
    if (expected.hit() && expected.t * glm::length(r.direction) < 2.0f) continue;
    hits += expected.hit() ? 1 : 0;
    TriangleIntersector a{mesh}, b{mesh}, c{mesh};
    const RayHit hb = bvh.closest_hit(r, a), hk = kd.closest_hit(r, b), hs = bsp.closest_hit(r, c);
    ASSERT_EQ(hb.hit(), expected.hit());
    ASSERT_EQ(hk.hit(), expected.hit());
    ASSERT_EQ(hs.hit(), expected.hit());
    const RayHit hw = wide.closest_hit(r);
    ASSERT_EQ(hw.hit(), expected.hit());
    const RayHit hl = kd_layout.closest_hit(r);
    ASSERT_EQ(hl.hit(), expected.hit());
    if (expected.hit()) {
      EXPECT_FLOAT_EQ(hb.t, expected.t);
      EXPECT_FLOAT_EQ(hk.t, expected.t);
      EXPECT_FLOAT_EQ(hs.t, expected.t);
      EXPECT_FLOAT_EQ(hw.t, expected.t);
      EXPECT_FLOAT_EQ(hl.t, expected.t);
    }
  }
  EXPECT_GT(hits, 100u);
}

TEST(RaysVsEmbree, DegenerateSets) {
  // One triangle, all vertices at one point, and empty input: every index agrees with Embree.
  cullkit::test::TriangleSet one{"one", {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {0, 1, 2}};
  check_all_indices(one, 400, 6);
  cullkit::test::TriangleSet point{"point", std::vector<glm::vec3>(30, glm::vec3(2.0f)), {}};
  for (std::uint32_t i = 0; i < 30; ++i) point.indices.push_back(i);
  const EmbreeScene oracle = EmbreeScene::from_triangles(point.positions, point.indices);
  const TriangleMeshView mesh{oracle.positions(), oracle.indices()};
  const Bvh bvh = Bvh::build(mesh);
  const KdTree kd = KdTree::build(mesh);
  const Bsp bsp = Bsp::build(mesh);
  for (const Ray& r : make_ray_mix(point.positions, point.indices, 200, 7)) {
    TriangleIntersector a{mesh}, b{mesh}, c{mesh};
    EXPECT_FALSE(oracle.intersect(r).hit());
    EXPECT_FALSE(bvh.closest_hit(r, a).hit());
    EXPECT_FALSE(kd.closest_hit(r, b).hit());
    EXPECT_FALSE(bsp.closest_hit(r, c).hit());
  }
  const TriangleMeshView empty{};
  TriangleIntersector e{empty};
  EXPECT_FALSE(Bvh::build(empty).closest_hit(Ray{}, e).hit());
  EXPECT_FALSE(KdTree::build(empty).closest_hit(Ray{}, e).hit());
  EXPECT_FALSE(Bsp::build(empty).closest_hit(Ray{}, e).hit());
}

}  // namespace
