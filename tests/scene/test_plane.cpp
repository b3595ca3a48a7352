// Plane construction and classification of boxes, spheres and oriented boxes, against the
// classification of every corner or of densely sampled surface points.
#include <cullkit/scene/plane.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "test_data.hpp"

namespace {

using cullkit::Plane;
using cullkit::PlaneSide;

Plane random_plane(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  glm::vec3 n(u(rng), u(rng), u(rng));
  if (rng() % 5 == 0) n = glm::vec3(0, 0, 0), n[rng() % 3] = (rng() % 2) ? 1.0f : -1.0f;  // Axis aligned.
  return cullkit::normalize(Plane{n, 3.0f * u(rng)});
}

PlaneSide classify_points(const Plane& p, const std::vector<glm::vec3>& pts) {
  bool all_in = true, all_out = true;
  for (const auto& q : pts) {
    const float d = p.distance(q);
    all_in &= d >= 0.0f;
    all_out &= d < 0.0f;
  }
  return all_in ? PlaneSide::inside : (all_out ? PlaneSide::outside : PlaneSide::straddling);
}

TEST(Plane, Construction) {
  const Plane p = cullkit::plane_from_points(glm::vec3(0, 0, 1), glm::vec3(1, 0, 1), glm::vec3(0, 1, 1));
  EXPECT_NEAR(p.normal.z, 1.0f, 1e-6f);  // Counter-clockwise seen from +z.
  EXPECT_NEAR(p.d, -1.0f, 1e-6f);
  std::mt19937 rng(31);
  std::uniform_real_distribution<float> u(-5.0f, 5.0f);
  for (int i = 0; i < 1000; ++i) {
    const glm::vec3 a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng)), c(u(rng), u(rng), u(rng));
    const Plane q = cullkit::plane_from_points(a, b, c);
    if (glm::length(glm::cross(b - a, c - a)) < 1e-2f) continue;
    EXPECT_NEAR(glm::length(q.normal), 1.0f, 1e-5f);
    for (const auto& v : {a, b, c}) EXPECT_NEAR(q.distance(v), 0.0f, 1e-4f);
    EXPECT_GT(q.distance(a + glm::cross(b - a, c - a)), 0.0f);
    const Plane r = cullkit::plane_from_point_normal(a, glm::vec3(0, 2, 0));
    EXPECT_NEAR(r.distance(a + glm::vec3(1, 0, 1)), 0.0f, 1e-5f);
    EXPECT_NEAR(cullkit::normalize(r).distance(a + glm::vec3(0, 3, 0)), 3.0f, 1e-5f);
  }
  const Plane zero{glm::vec3(0), 1.0f};
  EXPECT_EQ(cullkit::normalize(zero).d, 1.0f);  // Zero normal unchanged, no NaN.
}

TEST(Plane, AabbClassificationEqualsAllCornerTest) {
  std::mt19937 rng(32);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  int counts[3] = {};
  for (int iter = 0; iter < 50000; ++iter) {
    const Plane p = random_plane(rng);
    glm::vec3 lo(u(rng), u(rng), u(rng));
    glm::vec3 hi = lo + glm::abs(glm::vec3(u(rng), u(rng), u(rng)));
    if (iter % 7 == 0) hi.x = lo.x;  // Zero extent.
    const cullkit::Aabb box{lo, hi};
    const auto cs = cullkit::corners(box);
    const PlaneSide ref = classify_points(p, std::vector<glm::vec3>(cs.begin(), cs.end()));
    ASSERT_EQ(cullkit::classify(p, box), ref) << iter;
    ++counts[static_cast<int>(ref)];
  }
  for (int c : counts) EXPECT_GT(c, 2000);
  // A box touching the plane from the front is inside; from behind it straddles.
  const Plane z{glm::vec3(0, 0, 1), 0.0f};
  EXPECT_EQ(cullkit::classify(z, cullkit::Aabb{glm::vec3(0), glm::vec3(1)}), PlaneSide::inside);
  EXPECT_EQ(cullkit::classify(z, cullkit::Aabb{glm::vec3(-1), glm::vec3(0)}), PlaneSide::straddling);
  // Empty and NaN volumes are never classified with confidence.
  const Plane diag = cullkit::normalize(Plane{glm::vec3(1, 1, 1), 0.0f});
  EXPECT_EQ(cullkit::classify(diag, cullkit::Aabb{}), PlaneSide::straddling);
  EXPECT_EQ(cullkit::classify(diag, cullkit::Aabb{glm::vec3(std::nanf("")), glm::vec3(1)}),
            PlaneSide::straddling);
  EXPECT_EQ(cullkit::classify(diag, cullkit::Sphere{}), PlaneSide::straddling);
  EXPECT_EQ(cullkit::classify(diag, cullkit::Obb{}), PlaneSide::straddling);
}

TEST(Plane, SphereClassificationMatchesSampledSurface) {
  std::mt19937 rng(33);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  std::normal_distribution<float> g(0.0f, 1.0f);
  int counts[3] = {};
  for (int iter = 0; iter < 5000; ++iter) {
    const Plane p = random_plane(rng);
    const cullkit::Sphere s{glm::vec3(u(rng), u(rng), u(rng)), std::abs(u(rng))};
    const double dist = glm::dot(glm::dvec3(p.normal), glm::dvec3(s.center)) + p.d;
    if (std::abs(std::abs(dist) - s.radius) < 1e-4) continue;  // Too close to call in float.
    std::vector<glm::vec3> pts;
    for (int k = 0; k < 400; ++k)
      pts.push_back(s.center + s.radius * glm::normalize(glm::vec3(g(rng), g(rng), g(rng))));
    pts.push_back(s.center - s.radius * p.normal);  // Extreme points along the normal.
    pts.push_back(s.center + s.radius * p.normal);
    const PlaneSide got = cullkit::classify(p, s);
    ASSERT_EQ(got, classify_points(p, pts)) << iter;
    ++counts[static_cast<int>(got)];
  }
  for (int c : counts) EXPECT_GT(c, 200);
}

TEST(Plane, ObbClassificationMatchesCorners) {
  std::mt19937 rng(34);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  int counts[3] = {};
  for (int iter = 0; iter < 8000 / cullkit::test::sanitizer_divisor(); ++iter) {
    const Plane p = random_plane(rng);
    std::vector<glm::vec3> pts;
    for (int k = 0; k < 6; ++k) pts.emplace_back(u(rng), u(rng), u(rng));
    const cullkit::Obb box = cullkit::obb_from_points(pts);
    const auto cs = cullkit::corners(box);
    // Reference in double on the corners; near-touching cases are skipped.
    double lo = 1e300, hi = -1e300;
    for (const auto& c : cs) {
      const double d = glm::dot(glm::dvec3(p.normal), glm::dvec3(c)) + p.d;
      lo = std::min(lo, d), hi = std::max(hi, d);
    }
    if (std::abs(lo) < 1e-4 || std::abs(hi) < 1e-4) continue;
    const PlaneSide ref = lo >= 0 ? PlaneSide::inside : (hi < 0 ? PlaneSide::outside : PlaneSide::straddling);
    const PlaneSide got = cullkit::classify(p, box);
    ASSERT_EQ(got, ref) << iter;
    ++counts[static_cast<int>(got)];
    // Conservative use: an OBB classified outside has every input point outside.
    if (got == PlaneSide::outside) {
      for (const auto& q : pts) ASSERT_LT(p.distance(q), 0.0f);
    }
  }
  for (int c : counts) EXPECT_GT(c, 40);
}

}  // namespace
