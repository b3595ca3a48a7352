#pragma once
// Checks shared by the tests of the ray layouts (RayBvh, RayKdTree): behaviour on a single
// triangle (hit, ray intervals, untraceable and edge-on rays), on triangles collapsed to a point,
// concurrent queries agreeing with serial ones, and batch queries (closest_hits / any_hits in
// every RayBatchMode) equal to single-ray queries.
#include <cullkit/oracle/ray_check.hpp>
#include <cullkit/spatial/triangle_rays.hpp>

#include <gtest/gtest.h>

#include "ray_test_meshes.hpp"

#include <cstdint>
#include <initializer_list>
#include <limits>
#include <span>
#include <thread>
#include <vector>

namespace cullkit::test {

/// The unit right triangle (0,0,0), (1,0,0), (0,1,0) as a mesh.
struct OneTriangle {
  std::vector<glm::vec3> positions{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};  ///< Its corners.
  std::vector<std::uint32_t> indices{0, 1, 2};                        ///< One triangle.
  /// The mesh view (valid while this object lives).
  [[nodiscard]] TriangleMeshView mesh() const { return {positions, indices}; }
};

/// `layout` (built over OneTriangle) hits it at t = 2 from above, respects [tmin, tmax], and
/// misses with untraceable rays (NaN/Inf origin or direction, zero direction, tmin > tmax) and an
/// edge-on ray.
template <RayLayout Layout>
void expect_one_triangle_behaviour(const Layout& layout) {
  Ray ray{{0.25f, 0.25f, 2.0f}, {0.0f, 0.0f, -1.0f}};
  const RayHit h = layout.closest_hit(ray);
  ASSERT_TRUE(h.hit());
  EXPECT_EQ(h.id, 0u);
  EXPECT_FLOAT_EQ(h.t, 2.0f);
  EXPECT_TRUE(layout.any_hit(ray));
  ray.tmax = 1.5f;
  EXPECT_FALSE(layout.closest_hit(ray).hit());
  EXPECT_FALSE(layout.any_hit(ray));
  ray.tmax = 3.0f;
  ray.tmin = 2.5f;
  EXPECT_FALSE(layout.closest_hit(ray).hit());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (const Ray& bad : {Ray{{nan, 0.25f, 2.0f}, {0, 0, -1}}, Ray{{0.25f, 0.25f, 2.0f}, {0, 0, 0}},
                         Ray{{0.25f, 0.25f, 2.0f}, {0, 0, -1}, 3.0f, 1.0f},
                         Ray{{0.25f, 0.25f, inf}, {0, 0, -1}}, Ray{{0.25f, 0.25f, 2.0f}, {0, nan, -1}}}) {
    EXPECT_FALSE(layout.closest_hit(bad).hit());
    EXPECT_FALSE(layout.any_hit(bad));
  }
  // Edge-on (ray in the triangle's plane): ill-posed, no hit.
  EXPECT_FALSE(layout.closest_hit(Ray{{-1.0f, 0.25f, 0.0f}, {1.0f, 0.0f, 0.0f}}).hit());
}

/// The prepared layout of `Index` over 30 triangles whose vertices all lie at one point: no ray
/// of the mix hits anything.
template <class Index>
void expect_point_triangles_never_hit() {
  const std::vector<glm::vec3> point(30, glm::vec3(2.0f));
  std::vector<std::uint32_t> point_idx;
  for (std::uint32_t i = 0; i < 30; ++i) point_idx.push_back(i);
  const TriangleMeshView collapsed{point, point_idx};
  const auto layout = prepare_triangles(Index::build(collapsed), collapsed);
  for (const Ray& r : make_ray_mix(point, point_idx, 200, 7)) EXPECT_FALSE(layout.closest_hit(r).hit());
}

/// Two threads tracing `rays` through `layout` (in opposite orders) get the serial answers.
template <RayLayout Layout>
void expect_concurrent_queries_agree(const Layout& layout, std::span<const Ray> rays) {
  std::vector<RayHit> serial(rays.size());
  for (std::size_t i = 0; i < rays.size(); ++i) serial[i] = layout.closest_hit(rays[i]);
  std::vector<RayHit> a(rays.size()), b(rays.size());
  std::thread ta([&] {
    for (std::size_t i = 0; i < rays.size(); ++i) a[i] = layout.closest_hit(rays[i]);
  });
  std::thread tb([&] {
    for (std::size_t i = rays.size(); i-- > 0;) b[i] = layout.closest_hit(rays[i]);
  });
  ta.join();
  tb.join();
  for (std::size_t i = 0; i < rays.size(); ++i) {
    EXPECT_EQ(a[i].id, serial[i].id);
    EXPECT_EQ(b[i].id, serial[i].id);
    EXPECT_EQ(a[i].t, serial[i].t);
    EXPECT_EQ(b[i].t, serial[i].t);
  }
}

/// `rays` with untraceable rays (NaN origin, zero direction, tmin > tmax) spliced in every 7th
/// slot, so a batch also has rays that finish before their first step.
inline std::vector<Ray> with_untraceable_rays(std::span<const Ray> rays) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const Ray bad[] = {Ray{{nan, 0.0f, 0.0f}, {0, 0, -1}}, Ray{{0.0f, 0.0f, 0.0f}, {0, 0, 0}},
                     Ray{{0.0f, 0.0f, 0.0f}, {0, 0, -1}, 3.0f, 1.0f}};
  std::vector<Ray> out;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    if (i % 7 == 3) out.push_back(bad[(i / 7) % 3]);
    out.push_back(rays[i]);
  }
  return out;
}

/// Batch queries of `layout` in each of `modes` equal its single-ray queries ray for ray (the same
/// triangle and the same t bit for bit; the same occlusion); a batch whose output span has the
/// wrong size is refused and leaves the output untouched; an empty batch succeeds.
template <RayLayout Layout>
void expect_batches_equal_single_rays(const Layout& layout, std::span<const Ray> rays,
                                      std::initializer_list<RayBatchMode> modes = {
                                          RayBatchMode::automatic, RayBatchMode::sequential,
                                          RayBatchMode::interleaved}) {
  std::vector<RayHit> single(rays.size());
  std::vector<std::uint8_t> single_any(rays.size());
  std::size_t hits = 0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    single[i] = layout.closest_hit(rays[i]);
    single_any[i] = layout.any_hit(rays[i]) ? 1 : 0;
    hits += single[i].hit() ? 1 : 0;
  }
  EXPECT_GT(hits, rays.size() / 8) << "the batch must hit the geometry often";
  for (const RayBatchMode mode : modes) {
    SCOPED_TRACE(static_cast<int>(mode));
    std::vector<RayHit> batch(rays.size());
    ASSERT_TRUE(layout.closest_hits(rays, batch, mode));
    std::size_t differ = 0;
    for (std::size_t i = 0; i < rays.size(); ++i) {
      if (batch[i].id != single[i].id || batch[i].t != single[i].t) {
        if (++differ <= 3) {
          ADD_FAILURE() << "ray " << i << ": batch " << batch[i].id << " t " << batch[i].t << ", single "
                        << single[i].id << " t " << single[i].t;
        }
      }
    }
    EXPECT_EQ(differ, 0u);
    std::vector<std::uint8_t> occluded(rays.size(), 7);
    ASSERT_TRUE(layout.any_hits(rays, occluded, mode));
    std::size_t any_differ = 0;
    for (std::size_t i = 0; i < rays.size(); ++i) any_differ += occluded[i] != single_any[i] ? 1 : 0;
    EXPECT_EQ(any_differ, 0u);
    // Size mismatches are refused before anything is written.
    if (!rays.empty()) {
      std::vector<RayHit> short_hits(rays.size() - 1, RayHit{5u, 1.0f});
      EXPECT_FALSE(layout.closest_hits(rays, short_hits, mode));
      for (const RayHit& h : short_hits) EXPECT_EQ(h.id, 5u);
      std::vector<std::uint8_t> long_occluded(rays.size() + 1, 9);
      EXPECT_FALSE(layout.any_hits(rays, long_occluded, mode));
      for (const std::uint8_t o : long_occluded) EXPECT_EQ(o, 9);
    }
    EXPECT_TRUE(layout.closest_hits({}, {}, mode));
    EXPECT_TRUE(layout.any_hits({}, {}, mode));
  }
}

/// check(mesh, rays) on each generated set of the batch tests (heightfield, soup, box city, axis
/// grid) with `ray_count` rays of its mix and untraceable rays spliced in.
template <class Check>
void for_each_batch_set(std::size_t ray_count, Check&& check) {
  std::uint64_t seed = 40;
  for (const TriangleSet& set :
       {heightfield(40, 1), triangle_soup(1500, 2), box_city(150, 3), axis_grid(20)}) {
    SCOPED_TRACE(set.name);
    const TriangleMeshView mesh{set.positions, set.indices};
    check(mesh, with_untraceable_rays(make_ray_mix(set.positions, set.indices, ray_count, ++seed)));
  }
}

/// Batches on the OneTriangle layout `root_leaf` (a tree that is one leaf: all hits, mixed with
/// untraceable rays) equal its single-ray queries, and on an empty layout every ray misses.
template <RayLayout Layout>
void expect_root_leaf_and_empty_batches(const Layout& root_leaf) {
  const std::vector<Ray> down(37, Ray{{0.25f, 0.25f, 2.0f}, {0.0f, 0.0f, -1.0f}});
  expect_batches_equal_single_rays(root_leaf, with_untraceable_rays(down));
  std::vector<RayHit> hits(down.size());
  ASSERT_TRUE(Layout{}.closest_hits(down, hits, RayBatchMode::interleaved));
  for (const RayHit& h : hits) EXPECT_FALSE(h.hit());
}

/// Two threads running interleaved batches of `rays` through `layout` at once get the serial
/// single-ray answers.
template <RayLayout Layout>
void expect_concurrent_batches_agree(const Layout& layout, std::span<const Ray> rays) {
  std::vector<RayHit> serial(rays.size());
  for (std::size_t i = 0; i < rays.size(); ++i) serial[i] = layout.closest_hit(rays[i]);
  std::vector<RayHit> a(rays.size()), b(rays.size());
  bool ok_a = false, ok_b = false;
  std::thread ta([&] { ok_a = layout.closest_hits(rays, a, RayBatchMode::interleaved); });
  std::thread tb([&] { ok_b = layout.closest_hits(rays, b, RayBatchMode::interleaved); });
  ta.join();
  tb.join();
  EXPECT_TRUE(ok_a);
  EXPECT_TRUE(ok_b);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    differ += a[i].id != serial[i].id || a[i].t != serial[i].t ? 1 : 0;
    differ += b[i].id != serial[i].id || b[i].t != serial[i].t ? 1 : 0;
  }
  EXPECT_EQ(differ, 0u);
}

}  // namespace cullkit::test
