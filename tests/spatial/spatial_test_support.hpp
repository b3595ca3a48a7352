// Shared helpers of the spatial tests: seeded random primitives, frusta and the brute-force
// references every index query is compared with.
#pragma once
#include <cullkit/spatial/query.hpp>

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <random>
#include <span>
#include <vector>

#include "plane_set_visitor.hpp"

namespace cullkit::test {

/// Random boxes: uniform centres in [-extent, extent]^3, sizes log-uniform from tiny to large
/// (a few huge ones so that loose trees keep objects at many depths), some flat or point-like.
inline std::vector<BoxPrimitive> random_boxes(std::size_t n, std::uint32_t seed, float extent = 100.0f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> pos(-extent, extent);
  std::uniform_real_distribution<float> lg(-3.0f, 1.3f);
  std::uniform_int_distribution<int> kind(0, 19);
  std::vector<BoxPrimitive> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const glm::vec3 c(pos(rng), pos(rng), pos(rng));
    glm::vec3 h(std::pow(10.0f, lg(rng)), std::pow(10.0f, lg(rng)), std::pow(10.0f, lg(rng)));
    const int k = kind(rng);
    if (k == 0) h = glm::vec3(0.0f);  // a point
    if (k == 1) h.y = 0.0f;           // flat
    if (k == 2) h *= extent * 0.05f;  // big
    out[i] = BoxPrimitive{static_cast<PrimitiveId>(1000 + 3 * i), Aabb{c - h, c + h}};
  }
  return out;
}

/// The six planes (inside = positive) of a random perspective frustum looking into the scene.
inline std::array<Plane, 6> random_frustum(std::mt19937& rng, float extent = 100.0f) {
  std::uniform_real_distribution<float> pos(-extent * 1.5f, extent * 1.5f);
  std::uniform_real_distribution<float> fov(0.3f, 2.0f);
  std::uniform_real_distribution<float> aspect(0.5f, 2.0f);
  std::uniform_real_distribution<float> far(extent * 0.2f, extent * 3.0f);
  const glm::vec3 eye(pos(rng), pos(rng), pos(rng));
  glm::vec3 target(pos(rng) * 0.3f, pos(rng) * 0.3f, pos(rng) * 0.3f);
  if (glm::length(target - eye) < 1.0f) target += glm::vec3(5.0f, 0.0f, 0.0f);
  const glm::vec3 fwd = glm::normalize(target - eye);
  const glm::vec3 up = std::abs(fwd.y) > 0.95f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
  const glm::mat4 vp = glm::perspective(fov(rng), aspect(rng), 0.5f, far(rng)) * glm::lookAt(eye, target, up);
  // Gribb-Hartmann: rows of the clip matrix; OpenGL clip volume -w <= x, y, z <= w.
  const glm::mat4 m = glm::transpose(vp);
  const glm::vec4 rows[4] = {m[0], m[1], m[2], m[3]};
  const glm::vec4 p[6] = {rows[3] + rows[0], rows[3] - rows[0], rows[3] + rows[1],
                          rows[3] - rows[1], rows[3] + rows[2], rows[3] - rows[2]};
  std::array<Plane, 6> planes;
  for (int i = 0; i < 6; ++i) {
    const float len = glm::length(glm::vec3(p[i]));
    planes[static_cast<std::size_t>(i)] = Plane{glm::vec3(p[i]) / len, p[i].w / len};
  }
  return planes;
}

/// Brute force: ids of primitives not outside any plane (the index's frustum result set).
inline std::vector<PrimitiveId> brute_frustum(std::span<const Plane> planes,
                                              std::span<const BoxPrimitive> prims) {
  std::vector<PrimitiveId> out;
  for (const BoxPrimitive& p : prims) {
    if (classify_planes(planes, p.bounds, all_planes).containment != Containment::outside)
      out.push_back(p.id);
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// Brute force box overlap.
inline std::vector<PrimitiveId> brute_overlap(const Aabb& q, std::span<const BoxPrimitive> prims) {
  std::vector<PrimitiveId> out;
  for (const BoxPrimitive& p : prims) {
    if (detail::boxes_overlap(p.bounds, q)) out.push_back(p.id);
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// Brute force sphere overlap.
inline std::vector<PrimitiveId> brute_overlap(const Sphere& q, std::span<const BoxPrimitive> prims) {
  std::vector<PrimitiveId> out;
  for (const BoxPrimitive& p : prims) {
    if (detail::sphere_box_overlap(q, p.bounds)) out.push_back(p.id);
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// Runs the index's frustum query with a PlaneSetCollector; sorted ids (each must appear once).
template <class Index>
std::vector<PrimitiveId> index_frustum(const Index& index, std::span<const Plane> planes,
                                       QueryScratch& scratch, std::size_t capacity) {
  std::vector<PrimitiveId> buffer(capacity);
  PlaneSetCollector c{planes, buffer};
  index.frustum(c, scratch);
  EXPECT_EQ(c.overflow, 0u);
  buffer.resize(c.count);
  std::sort(buffer.begin(), buffer.end());
  EXPECT_TRUE(std::adjacent_find(buffer.begin(), buffer.end()) == buffer.end()) << "an id was emitted twice";
  return buffer;
}

/// Runs an overlap query; sorted ids, checks uniqueness.
template <class Index, class Q>
std::vector<PrimitiveId> index_overlap(const Index& index, const Q& q, QueryScratch& scratch) {
  std::vector<PrimitiveId> out;
  index.overlap(
      q, [&](PrimitiveId id) { out.push_back(id); }, scratch);
  std::sort(out.begin(), out.end());
  EXPECT_TRUE(std::adjacent_find(out.begin(), out.end()) == out.end()) << "an id was reported twice";
  return out;
}

/// Random query box / sphere inside the scene.
inline Aabb random_query_box(std::mt19937& rng, float extent = 100.0f) {
  std::uniform_real_distribution<float> pos(-extent, extent);
  std::uniform_real_distribution<float> size(0.0f, extent * 0.4f);
  const glm::vec3 c(pos(rng), pos(rng), pos(rng));
  const glm::vec3 h(size(rng), size(rng), size(rng));
  return Aabb{c - h, c + h};
}
/// Random query sphere.
inline Sphere random_query_sphere(std::mt19937& rng, float extent = 100.0f) {
  std::uniform_real_distribution<float> pos(-extent, extent);
  std::uniform_real_distribution<float> size(0.0f, extent * 0.4f);
  return Sphere{glm::vec3(pos(rng), pos(rng), pos(rng)), size(rng)};
}

/// Compares every object-level query of `index` with brute force over `prims` (`queries` each).
template <class Index>
void expect_object_queries_match(const Index& index, std::span<const BoxPrimitive> prims, std::uint32_t seed,
                                 int queries) {
  std::mt19937 rng(seed);
  QueryScratch scratch;
  std::size_t nonempty = 0;
  for (int q = 0; q < queries; ++q) {
    const auto planes = random_frustum(rng);
    const auto expected = brute_frustum(planes, prims);
    ASSERT_EQ(index_frustum(index, planes, scratch, prims.size() + 1), expected) << "frustum query " << q;
    const Aabb box = random_query_box(rng);
    const auto expected_box = brute_overlap(box, prims);
    ASSERT_EQ(index_overlap(index, box, scratch), expected_box) << "box query " << q;
    const Sphere sphere = random_query_sphere(rng);
    ASSERT_EQ(index_overlap(index, sphere, scratch), brute_overlap(sphere, prims)) << "sphere query " << q;
    nonempty += expected.empty() ? 0 : 1;
  }
  if (prims.size() > 100 && queries > 4) {
    EXPECT_GT(nonempty, 0u) << "the random frusta must see something";
  }
}

/// Random ray mix: origins inside and outside the box, all directions, some axis-parallel.
inline std::vector<Ray> random_rays(const Aabb& scene, std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::vector<Ray> rays(n);
  const glm::vec3 size = scene.max - scene.min;
  for (std::size_t i = 0; i < n; ++i) {
    Ray& r = rays[i];
    const bool inside = (i % 2) == 0;
    const glm::vec3 rnd(u(rng), u(rng), u(rng));
    r.origin = inside ? scene.min + rnd * size : scene.center() + (rnd - 0.5f) * size * 3.0f;
    glm::vec3 d(g(rng), g(rng), g(rng));
    if (i % 7 == 3) {  // axis-parallel
      const int a = static_cast<int>(i / 7) % 3;
      d = glm::vec3(0.0f);
      d[a] = (i % 2) ? 1.0f : -1.0f;
    } else if (!inside) {  // aim from outside towards a point in the box
      const glm::vec3 target = scene.min + glm::vec3(u(rng), u(rng), u(rng)) * size;
      d = target - r.origin;
    }
    if (glm::length(d) == 0.0f) d = glm::vec3(0, 0, 1);
    r.direction = d;
  }
  return rays;
}

/// Runs build() with `threads` workers: global_control caps the parallelism, a task_arena of that
/// size runs the build (8 arenas on a 2-core machine still oversubscribe the same way).
template <class F>
auto build_with_threads(int threads, F&& build) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  tbb::task_arena arena(threads);
  return arena.execute([&] { return build(); });
}

/// True when a and b hold the same bytes (node and reference arrays of two builds).
template <class T>
bool same_bytes(std::span<const T> a, std::span<const T> b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size_bytes()) == 0);
}

}  // namespace cullkit::test
