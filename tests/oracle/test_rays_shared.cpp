// Closest hits of our BVH, KD-tree and BSP equal Embree's on every shared glTF scene
// (manifest.json): 100,000 rays of the mix per scene (scaled down under the sanitizers),
// each structure built once per scene. The BSP traces 5,000 rays per scene of up to
// bsp_triangle_limit triangles: its ray traversal tests the triangles kept at inner nodes (those
// straddling or lying on a split plane) on every visit, about 1.5 ms per ray on 60k-triangle
// scenes (docs/spatial.md). Under the sanitizers (~10x slower) KD-tree and BSP are checked on
// the smaller scenes only; Release CI covers them all.
#include <cullkit/oracle/embree_scene.hpp>
#include <cullkit/oracle/ray_check.hpp>
#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/spatial/bsp.hpp>
#include <cullkit/spatial/bvh.hpp>
#include <cullkit/spatial/kd_tree.hpp>
#include <cullkit/spatial/triangle_rays.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <limits>

#include "ray_layout_checks.hpp"
#include "test_data.hpp"

namespace {

using namespace cullkit;

constexpr std::size_t divisor = static_cast<std::size_t>(cullkit::test::sanitizer_divisor());
constexpr std::size_t bsp_triangle_limit = divisor > 1 ? 10000 : 70000;
constexpr std::size_t bsp_rays = 5000 / divisor;
constexpr std::size_t kd_triangle_limit = divisor > 1 ? 30000 : std::numeric_limits<std::size_t>::max();

double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

template <class Index>
void expect_agreement(const Index& index, const EmbreeScene& oracle, std::span<const Ray> rays,
                      std::span<const OracleHit> reference, const std::string& what) {
  const TriangleMeshView mesh{oracle.positions(), oracle.indices()};
  std::size_t mismatches = 0, ties = 0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    TriangleIntersector isect{mesh};
    const RayHit ours = index.closest_hit(rays[i], isect);
    const HitAgreement a = compare_hits(rays[i], reference[i], ours.id, ours.t, mesh.positions, mesh.indices);
    ties += a == HitAgreement::edge_tie ? 1 : 0;
    if (a == HitAgreement::mismatch && ++mismatches <= 3) {
      ADD_FAILURE() << what << " ray " << i << ": ours " << ours.id << " t " << ours.t << ", Embree "
                    << reference[i].triangle << " t " << reference[i].t;
    }
  }
  EXPECT_EQ(mismatches, 0u) << what;
  // Ties need a ray within ~32 ulp of an edge: a few per thousand rays of the grazing mix.
  EXPECT_LE(ties, rays.size() / 50) << what;
}

// Builds an index (timed), checks it against Embree on the rays and prints the times.
template <class Build>
auto build_and_check(Build&& build, const EmbreeScene& oracle, std::span<const Ray> rays,
                     std::span<const OracleHit> reference, const std::string& what) {
  const auto start = std::chrono::steady_clock::now();
  auto index = build();
  const double build_ms = ms_since(start);
  expect_agreement(index, oracle, rays, reference, what);
  std::printf("%s: build %.0f ms, build + %zu rays %.0f ms\n", what.c_str(), build_ms, rays.size(),
              ms_since(start));
  return index;
}

TEST(RaysVsEmbreeShared, EverySharedSceneEveryStructure) {
  CULLKIT_REQUIRE_SHARED_DATA(data);
  std::ifstream in(data / "scenes" / "manifest.json");
  ASSERT_TRUE(in.good());
  const nlohmann::json manifest = nlohmann::json::parse(in);
  const std::size_t ray_count = 100000 / divisor;
  std::size_t scenes = 0, hits = 0, total = 0, bsp_scenes = 0;
  for (const auto& entry : manifest) {
    const std::string name = entry.at("name").get<std::string>();
    SCOPED_TRACE(name);
    const EmbreeScene oracle =
        EmbreeScene::from_scene(load_gltf(data / "scenes" / name / entry.at("main").get<std::string>()));
    const TriangleMeshView mesh{oracle.positions(), oracle.indices()};
    const std::vector<Ray> rays = make_ray_mix(mesh.positions, mesh.indices, ray_count, 1 + scenes);
    std::vector<OracleHit> reference(rays.size());
    for (std::size_t i = 0; i < rays.size(); ++i) {
      reference[i] = oracle.intersect(rays[i]);
      hits += reference[i].hit() ? 1 : 0;
    }
    total += rays.size();
    {
      const Bvh index =
          build_and_check([&] { return Bvh::build(mesh); }, oracle, rays, reference, name + " bvh");
      // The scalar by-slot path (triangles gathered in leaf order, intersector called by leaf
      // slot) gives bit-identical answers to the reference intersector by id.
      static_assert(HasLeafSlots<Bvh>);
      const PreparedTriangles by_slot(mesh, index.leaf_ids());
      // The 4-wide RayBvh (what prepare_triangles() builds for a Bvh) runs the same triangle test
      // bit for bit but visits in another order (exact ties go to the smaller id) and skips the
      // box tests inside merged leaves, so where the reference's box test drops a triangle the
      // float edge test would accept (the ray passes within rounding of its boundary) the two may
      // differ. Each RayBvh hit must be one the reference test reports at exactly that t, agree
      // with the reference hit by the rules (compare_hits), and differences within
      // rounding must stay rare.
      const RayBvh wide = prepare_triangles(index, mesh);
      std::size_t differ = 0, wide_same = 0, wide_ties = 0, wide_other = 0, wide_bad = 0;
      std::size_t wide_mismatches = 0, any_differ = 0;
      for (std::size_t i = 0; i < rays.size(); ++i) {
        TriangleIntersector reference_isect{mesh};
        const RayHit a = index.closest_hit(rays[i], reference_isect);
        const RayHit b = closest_triangle_hit(index, by_slot, rays[i]);
        differ += (a.id != b.id || a.t != b.t) ? 1 : 0;
        const RayHit w = closest_triangle_hit(index, wide, rays[i]);
        TriangleIntersector probe{mesh};
        if (w.id == a.id && w.t == a.t) {
          ++wide_same;
        } else if (w.hit() && probe(w.id, rays[i]) != w.t) {
          ++wide_bad;  // not a hit of the reference test
        } else if (w.t == a.t) {
          ++wide_ties;  // another triangle at the same t
        } else {
          OracleHit as_reference;
          as_reference.t = a.t;
          as_reference.triangle = a.id;
          const HitAgreement r = compare_hits(rays[i], as_reference, w.id, w.t, mesh.positions, mesh.indices);
          ++(r == HitAgreement::mismatch ? wide_bad : wide_other);
        }
        const HitAgreement agreement =
            compare_hits(rays[i], reference[i], w.id, w.t, mesh.positions, mesh.indices);
        wide_mismatches += agreement == HitAgreement::mismatch ? 1 : 0;
        // Occlusion agrees with Embree wherever the closest hits agree (not on edge ties).
        if (i % 4 == 0 && agreement == HitAgreement::same) {
          any_differ += any_triangle_hit(index, wide, rays[i]) != oracle.occluded(rays[i]) ? 1 : 0;
        }
      }
      EXPECT_EQ(differ, 0u) << name << " bvh leaf-slot path";
      EXPECT_EQ(wide_bad, 0u) << name << " RayBvh vs reference";
      // Ties are legitimate (checked above: the reference test hits that triangle at that t);
      // RayBvh breaks them by the smaller id, the binary traversal by visiting order.
      EXPECT_LE(wide_other, rays.size() / 500 + 1) << name << " RayBvh differences within rounding";
      EXPECT_EQ(wide_mismatches, 0u) << name << " RayBvh vs Embree";
      EXPECT_EQ(any_differ, 0u) << name << " RayBvh any_hit vs Embree occluded";
      std::printf("%s RayBvh vs reference: %zu identical, %zu same t other triangle, %zu within rounding\n",
                  name.c_str(), wide_same, wide_ties, wide_other);
      // The interleaved batch query (what closest_hits() runs on a large layout) gives the same
      // answers as single rays here too, on real scenes of every size.
      cullkit::test::expect_batches_equal_single_rays(wide, rays, {RayBatchMode::interleaved});
    }
    if (mesh.triangle_count() <= kd_triangle_limit) {
      (void)build_and_check([&] { return KdTree::build(mesh); }, oracle, rays, reference, name + " kdtree");
      // The ray layout over the ray configuration: the same t as that tree's own traversal on
      // every ray (same cells, bit-identical triangle test), another triangle only on an exact
      // tie, and Embree's answer.
      const KdTree tree = build_and_check([&] { return KdTree::build(mesh, KdTreeConfig::for_rays()); },
                                          oracle, rays, reference, name + " kdtree for_rays");
      const RayKdTree layout = prepare_triangles(tree, mesh);
      std::size_t other_t = 0, not_tie = 0, layout_mismatches = 0, layout_any_differ = 0;
      for (std::size_t i = 0; i < rays.size(); ++i) {
        TriangleIntersector scalar{mesh};
        const RayHit r = tree.closest_hit(rays[i], scalar);
        const RayHit w = closest_triangle_hit(tree, layout, rays[i]);
        TriangleIntersector probe{mesh};
        other_t += w.t != r.t ? 1 : 0;
        not_tie += w.t == r.t && w.id != r.id && probe(w.id, rays[i]) != w.t ? 1 : 0;
        const HitAgreement agreement =
            compare_hits(rays[i], reference[i], w.id, w.t, mesh.positions, mesh.indices);
        layout_mismatches += agreement == HitAgreement::mismatch ? 1 : 0;
        if (i % 4 == 0 && agreement == HitAgreement::same) {
          layout_any_differ += any_triangle_hit(tree, layout, rays[i]) != oracle.occluded(rays[i]) ? 1 : 0;
        }
      }
      EXPECT_EQ(other_t, 0u) << name << " RayKdTree t vs its tree's traversal";
      EXPECT_EQ(not_tie, 0u) << name << " RayKdTree other triangle without a tie";
      EXPECT_EQ(layout_any_differ, 0u) << name << " RayKdTree any_hit vs Embree occluded";
      EXPECT_EQ(layout_mismatches, 0u) << name << " RayKdTree vs Embree";
      cullkit::test::expect_batches_equal_single_rays(layout, rays, {RayBatchMode::interleaved});
    }
    if (mesh.triangle_count() <= bsp_triangle_limit) {
      const std::size_t n = std::min(bsp_rays, rays.size());
      (void)build_and_check([&] { return Bsp::build(mesh); }, oracle, std::span<const Ray>(rays).first(n),
                            std::span<const OracleHit>(reference).first(n), name + " bsp");
      ++bsp_scenes;
    }
    ++scenes;
  }
  EXPECT_GE(scenes, 11u);
  EXPECT_GE(bsp_scenes, divisor > 1 ? 3u : 8u);
  EXPECT_GT(hits, total / 4) << "the ray mix must hit the geometry often";
}

}  // namespace
