// Ray-box (slab), ray-sphere and ray-OBB intersection against double-precision references and
// dense parametric sampling, including parallel rays, rays on slab planes and infinities.
#include <cullkit/scene/obb.hpp>
#include <cullkit/scene/ray.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace {

using cullkit::Aabb;
using cullkit::Ray;
using cullkit::RayInterval;

constexpr float kInf = std::numeric_limits<float>::infinity();

// Exact-ish reference in double: the parameter interval where origin + t d is in the box, by
// clipping per axis (parallel axes handled by containment of the origin coordinate).
bool ref_slab(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& lo, const glm::dvec3& hi,
              double tmin, double tmax, double& t0, double& t1) {
  t0 = tmin;
  t1 = tmax;
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0.0) {
      if (o[k] < lo[k] || o[k] > hi[k]) return false;
      continue;
    }
    double a = (lo[k] - o[k]) / d[k], b = (hi[k] - o[k]) / d[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  return t0 <= t1;
}

// Distance (in box units) by which the ray segment misses the box: smallest over dense samples
// of the segment of the distance to the box. Used to excuse float hits the double test rejects.
double miss_distance(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& lo, const glm::dvec3& hi,
                     double tmin, double tmax) {
  double best = 1e300;
  const double a = std::max(tmin, -1e3), b = std::min(tmax, 1e3);
  for (int i = 0; i <= 4000; ++i) {
    const glm::dvec3 p = o + d * (a + (b - a) * i / 4000.0);
    const glm::dvec3 q = glm::clamp(p, lo, hi);
    best = std::min(best, glm::length(p - q));
  }
  return best;
}

TEST(Ray, SlabTestIsConservativeAgainstDoubleReference) {
  std::mt19937 rng(41);
  std::uniform_real_distribution<float> u(-4.0f, 4.0f);
  std::uniform_int_distribution<int> gi(-3, 3);
  int hits = 0, misses = 0;
  for (int iter = 0; iter < 100000; ++iter) {
    Aabb box;
    const glm::vec3 a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng));
    box.min = glm::min(a, b);
    box.max = glm::max(a, b);
    Ray ray;
    ray.origin = glm::vec3(u(rng), u(rng), u(rng)) * 2.0f;
    ray.direction = glm::vec3(u(rng), u(rng), u(rng));
    // Many special cases: zero components (parallel), origin on a slab plane, grazing rays,
    // axis-aligned boxes with zero extent, finite tmax, negative zero.
    const int kind = iter % 8;
    if (kind == 1) ray.direction[iter % 3] = 0.0f;
    if (kind == 2) ray.direction[iter % 3] = -0.0f, ray.origin[iter % 3] = box.min[iter % 3];
    if (kind == 3)
      ray.direction = glm::vec3(0), ray.direction[iter % 3] = 1.0f,
      ray.origin[(iter + 1) % 3] = box.max[(iter + 1) % 3];
    if (kind == 4) box.max[iter % 3] = box.min[iter % 3];
    if (kind == 5) ray.tmax = std::abs(u(rng));
    if (kind == 6) {  // Integer geometry: exact touching configurations.
      box.min = glm::vec3(gi(rng), gi(rng), gi(rng));
      box.max = box.min + glm::vec3(std::abs(gi(rng)), std::abs(gi(rng)), std::abs(gi(rng)));
      ray.origin = glm::vec3(gi(rng), gi(rng), gi(rng)) * 2.0f;
      ray.direction = glm::vec3(gi(rng), gi(rng), gi(rng));
    }
    if (kind == 7) {  // Aimed at a corner: grazing.
      const auto cs = cullkit::corners(box);
      ray.direction = cs[static_cast<std::size_t>(iter % 8)] - ray.origin;
    }
    RayInterval got{};
    const bool hit = cullkit::intersect(ray, box, got);
    double t0, t1;
    const bool ref = ref_slab(glm::dvec3(ray.origin), glm::dvec3(ray.direction), glm::dvec3(box.min),
                              glm::dvec3(box.max), ray.tmin, ray.tmax, t0, t1);
    if (ref) {
      // Never miss a hit, and the interval covers the exact one.
      ASSERT_TRUE(hit) << iter;
      ASSERT_LE(got.t_near, t0 + 1e-9) << iter;
      ASSERT_GE(got.t_far, std::min(t1, 1e30) - 1e-9 * std::abs(t1)) << iter;
      ++hits;
    } else if (hit) {
      // A conservative extra hit must be a near miss.
      ASSERT_LT(miss_distance(glm::dvec3(ray.origin), glm::dvec3(ray.direction), glm::dvec3(box.min),
                              glm::dvec3(box.max), ray.tmin, ray.tmax),
                1e-3)
          << iter;
    } else {
      ++misses;
    }
    if (hit) {
      ASSERT_FALSE(std::isnan(got.t_near) || std::isnan(got.t_far));
      ASSERT_LE(got.t_near, got.t_far);
      ASSERT_GE(got.t_near, ray.tmin);
      ASSERT_LE(got.t_far, ray.tmax);
    }
  }
  EXPECT_GT(hits, 10000);
  EXPECT_GT(misses, 10000);
}

TEST(Ray, SlabSpecialCases) {
  const Aabb box{glm::vec3(0), glm::vec3(1)};
  RayInterval r{};
  // Along the box's face plane x = 0 (origin exactly on the slab plane, direction 0 in x).
  EXPECT_TRUE(cullkit::intersect(Ray{glm::vec3(0, 0.5f, -5), glm::vec3(0, 0, 1)}, box, r));
  EXPECT_FALSE(std::isnan(r.t_near));
  EXPECT_NEAR(r.t_near, 5.0f, 1e-5f);
  EXPECT_NEAR(r.t_far, 6.0f, 1e-5f);
  // Same with negative zero.
  EXPECT_TRUE(cullkit::intersect(Ray{glm::vec3(1, 0.5f, -5), glm::vec3(-0.0f, 0, 1)}, box, r));
  // Parallel, just outside.
  EXPECT_FALSE(cullkit::intersect(Ray{glm::vec3(1.0001f, 0.5f, -5), glm::vec3(0, 0, 1)}, box, r));
  // Along an edge of a zero-thickness box.
  const Aabb flat{glm::vec3(0, 0, 0), glm::vec3(1, 1, 0)};
  EXPECT_TRUE(cullkit::intersect(Ray{glm::vec3(0, 0, -1), glm::vec3(0, 0, 1)}, flat, r));
  EXPECT_NEAR(r.t_near, 1.0f, 1e-5f);
  // Zero direction: a point; inside gives the whole interval.
  Ray point{glm::vec3(0.5f), glm::vec3(0), 0.0f, 2.0f};
  EXPECT_TRUE(cullkit::intersect(point, box, r));
  EXPECT_EQ(r.t_far, 2.0f);
  point.origin = glm::vec3(2);
  EXPECT_FALSE(cullkit::intersect(point, box, r));
  // Behind the origin: miss for tmin = 0.
  EXPECT_FALSE(cullkit::intersect(Ray{glm::vec3(0.5f, 0.5f, 3), glm::vec3(0, 0, 1)}, box, r));
  // Infinite box bounds.
  const Aabb half_space{glm::vec3(-kInf, -kInf, 0), glm::vec3(kInf, kInf, kInf)};
  EXPECT_TRUE(cullkit::intersect(Ray{glm::vec3(3, 4, -1), glm::vec3(0, 0, 1)}, half_space, r));
  EXPECT_NEAR(r.t_near, 1.0f, 1e-5f);
  EXPECT_EQ(r.t_far, kInf);
  // NaN never hits and never returns NaN.
  EXPECT_FALSE(cullkit::intersect(Ray{glm::vec3(std::nanf("")), glm::vec3(0, 0, 1)}, box, r));
  EXPECT_FALSE(cullkit::intersect(Ray{glm::vec3(0.5f), glm::vec3(std::nanf(""), 0, 1)}, box, r));
  EXPECT_FALSE(cullkit::intersect(Ray{glm::vec3(0.5f), glm::vec3(0, 0, 1)}, Aabb{}, r));
  // Huge coordinates.
  const Aabb far{glm::vec3(1e7f), glm::vec3(1e7f + 4)};
  EXPECT_TRUE(cullkit::intersect(Ray{glm::vec3(0), glm::vec3(1e7f + 2)}, far, r));
}

TEST(Ray, SphereAgainstDoubleReference) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> u(-4.0f, 4.0f);
  int hits = 0;
  for (int iter = 0; iter < 50000; ++iter) {
    const cullkit::Sphere s{glm::vec3(u(rng), u(rng), u(rng)), std::abs(u(rng)) * 0.5f};
    Ray ray{glm::vec3(u(rng), u(rng), u(rng)) * 3.0f, glm::vec3(u(rng), u(rng), u(rng))};
    if (iter % 2 == 0) ray.direction = s.center + glm::vec3(u(rng), u(rng), u(rng)) * 0.4f - ray.origin;
    if (iter % 5 == 0) ray.direction *= 1e-3f;
    if (iter % 7 == 0) ray.tmax = std::abs(u(rng)) * 3.0f;
    const glm::dvec3 o(ray.origin), d(ray.direction), c(s.center);
    const double a = glm::dot(d, d), b = glm::dot(o - c, d),
                 cc = glm::dot(o - c, o - c) - double(s.radius) * s.radius;
    const double disc = b * b - a * cc;
    RayInterval got{};
    const bool hit = cullkit::intersect(ray, s, got);
    // Closest distance of the segment to the centre decides, with a margin for rounding.
    double tc = std::clamp(-b / a, double(ray.tmin), double(ray.tmax));
    const double closest = glm::length(o + d * tc - c);
    if (closest < s.radius * (1 - 1e-4)) {
      ASSERT_TRUE(hit) << iter;
      const double r0 = (-b - std::sqrt(std::max(disc, 0.0))) / a,
                   r1 = (-b + std::sqrt(std::max(disc, 0.0))) / a;
      ASSERT_LE(got.t_near, std::max(r0, double(ray.tmin)) + 1e-6 * (1 + std::abs(r0)));
      ASSERT_GE(got.t_far, std::min(r1, double(ray.tmax)) - 1e-6 * (1 + std::abs(r1)));
      ++hits;
    } else if (closest > s.radius * (1 + 1e-4) + 1e-6) {
      ASSERT_FALSE(hit) << iter;
    }
  }
  EXPECT_GT(hits, 5000);
  RayInterval r{};
  EXPECT_TRUE(cullkit::intersect(Ray{glm::vec3(1, 0, -5), glm::vec3(0, 0, 1)},
                                 cullkit::Sphere{glm::vec3(0), 1.0f}, r));
  EXPECT_NEAR(r.t_near, 5.0f, 1e-4f);  // Tangent ray.
  EXPECT_FALSE(cullkit::intersect(Ray{glm::vec3(0), glm::vec3(0, 0, 1)}, cullkit::Sphere{}, r));
}

TEST(Ray, ObbMatchesSlabInBoxFrameInDouble) {
  std::mt19937 rng(43);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  int hits = 0;
  for (int iter = 0; iter < 50000; ++iter) {
    const glm::vec4 q = glm::normalize(glm::vec4(u(rng), u(rng), u(rng), u(rng)));
    const float x = q.x, y = q.y, z = q.z, w = q.w;
    cullkit::Obb box;
    box.axes = glm::mat3(1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y),
                         2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x),
                         2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y));
    box.center = 3.0f * glm::vec3(u(rng), u(rng), u(rng));
    box.half_extents = glm::vec3(0.05f) + glm::abs(glm::vec3(u(rng), u(rng), u(rng)));
    Ray ray{6.0f * glm::vec3(u(rng), u(rng), u(rng)), glm::vec3(u(rng), u(rng), u(rng))};
    if (iter % 2 == 1) ray.direction = box.center + glm::vec3(u(rng), u(rng), u(rng)) - ray.origin;
    if (iter % 4 == 0) ray.direction = box.axes[iter % 3];  // Parallel to a slab pair.
    if (iter % 8 == 0)
      ray.origin = box.center + box.axes * (glm::vec3(u(rng), u(rng), u(rng)) * box.half_extents) -
                   5.0f * ray.direction;
    // Reference: exact frame change in double, slab in double; margin through the sampled miss.
    const glm::dmat3 a(box.axes);
    const glm::dvec3 o = glm::transpose(a) * (glm::dvec3(ray.origin) - glm::dvec3(box.center));
    glm::dvec3 d = glm::transpose(a) * glm::dvec3(ray.direction);
    for (int k = 0; k < 3; ++k)
      if (std::abs(d[k]) < 1e-12) d[k] = 0.0;
    const glm::dvec3 h(box.half_extents);
    double t0, t1;
    const bool ref = ref_slab(o, d, -h, h, ray.tmin, ray.tmax, t0, t1);
    RayInterval got{};
    const bool hit = cullkit::intersect(ray, box, got);
    const glm::dvec3 hs = h * (1 - 1e-4);
    double s0, s1;
    if (ref_slab(o, d, -hs, hs, ray.tmin, ray.tmax, s0, s1)) {
      ASSERT_TRUE(hit) << iter;  // Robustly inside: must hit.
      ASSERT_LE(got.t_near, s0 + 1e-6);
      ++hits;
    }
    if (hit && !ref) {
      ASSERT_LT(miss_distance(o, d, -h, h, ray.tmin, ray.tmax), 1e-3) << iter;
    }
  }
  EXPECT_GT(hits, 5000);
}

}  // namespace
