#pragma once
// Checks shared by the tests of the ray layouts (RayBvh, RayKdTree): behaviour on a single
// triangle (hit, ray intervals, untraceable and edge-on rays), on triangles collapsed to a point,
// and concurrent queries agreeing with serial ones.
#include <cullkit/oracle/ray_check.hpp>
#include <cullkit/spatial/triangle_rays.hpp>

#include <gtest/gtest.h>

#include <limits>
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

}  // namespace cullkit::test
