// Bounding spheres: Ritter and Welzl construction against a brute-force minimal ball, merging,
// transformation and overlap tests against double-precision references.
#include <cullkit/scene/sphere.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "test_data.hpp"

namespace {

using cullkit::Sphere;

struct BallD {
  glm::dvec3 c;
  double r;
};

// Candidate balls through 1-4 points in double: the brute-force minimal ball is the smallest
// candidate that contains every point (the minimal ball is determined by at most 4 of them).
bool ball_through(const std::vector<glm::dvec3>& s, BallD& out) {
  if (s.size() == 1) {
    out = {s[0], 0.0};
    return true;
  }
  if (s.size() == 2) {
    out = {0.5 * (s[0] + s[1]), 0.5 * glm::length(s[0] - s[1])};
    return true;
  }
  // Centre c = s0 + x with x in the affine span: solve the Gram system 2 G a = diag(G).
  const std::size_t k = s.size() - 1;
  glm::dvec3 e[3];
  for (std::size_t i = 0; i < k; ++i) e[i] = s[i + 1] - s[0];
  double g[3][4] = {};
  for (std::size_t i = 0; i < k; ++i) {
    for (std::size_t j = 0; j < k; ++j) g[i][j] = 2.0 * glm::dot(e[i], e[j]);
    g[i][3] = glm::dot(e[i], e[i]);
  }
  // Gaussian elimination with partial pivoting.
  for (std::size_t col = 0; col < k; ++col) {
    std::size_t piv = col;
    for (std::size_t r = col + 1; r < k; ++r)
      if (std::abs(g[r][col]) > std::abs(g[piv][col])) piv = r;
    if (std::abs(g[piv][col]) < 1e-9 * (1.0 + std::abs(g[0][0]))) return false;
    for (int j = 0; j < 4; ++j) std::swap(g[col][j], g[piv][j]);
    for (std::size_t r = 0; r < k; ++r) {
      if (r == col) continue;
      const double f = g[r][col] / g[col][col];
      for (int j = 0; j < 4; ++j) g[r][j] -= f * g[col][j];
    }
  }
  glm::dvec3 x(0.0);
  for (std::size_t i = 0; i < k; ++i) x += e[i] * (g[i][3] / g[i][i]);
  out = {s[0] + x, glm::length(x)};
  return true;
}

double brute_min_radius(const std::vector<glm::vec3>& pts) {
  std::vector<glm::dvec3> p(pts.begin(), pts.end());
  const std::size_t n = p.size();
  double best = std::numeric_limits<double>::infinity();
  auto test = [&](const std::vector<glm::dvec3>& s) {
    BallD b;
    if (!ball_through(s, b) || b.r >= best) return;
    for (const auto& q : p)
      if (glm::length(q - b.c) > b.r * (1 + 1e-9) + 1e-9) return;
    best = b.r;
  };
  for (std::size_t a = 0; a < n; ++a) {
    test({p[a]});
    for (std::size_t b = a + 1; b < n; ++b) {
      test({p[a], p[b]});
      for (std::size_t c = b + 1; c < n; ++c) {
        test({p[a], p[b], p[c]});
        for (std::size_t d = c + 1; d < n; ++d) test({p[a], p[b], p[c], p[d]});
      }
    }
  }
  return best;
}

std::vector<std::vector<glm::vec3>> test_sets(std::mt19937& rng, int n, int count) {
  std::uniform_real_distribution<float> u(-10.0f, 10.0f);
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::vector<std::vector<glm::vec3>> sets;
  sets.push_back({glm::vec3(1.5f, -2.0f, 3.0f)});
  sets.push_back(std::vector<glm::vec3>(static_cast<std::size_t>(n), glm::vec3(-4.0f, 0.25f, 9.0f)));
  std::vector<glm::vec3> coplanar, collinear, huge, dup, cube, sphere_surface, circle;
  for (int i = 0; i < n; ++i) {
    coplanar.emplace_back(u(rng), 3.0f, u(rng));
    const float t = u(rng);
    collinear.emplace_back(1.0f + t, 2.0f - 2.0f * t, 0.5f * t);
    huge.emplace_back(1e7f + u(rng), -1e7f + u(rng), 1e7f + u(rng));
    dup.emplace_back(static_cast<float>(i % 3), static_cast<float>(i % 2), 0.0f);
    cube.emplace_back((i & 1) ? 1.0f : -1.0f, (i & 2) ? 2.0f : -2.0f, (i & 4) ? 3.0f : -3.0f);
    glm::vec3 d(g(rng), g(rng), g(rng));
    sphere_surface.push_back(glm::vec3(5, 5, 5) + 4.0f * glm::normalize(d));
    const float a = 6.2831853f * static_cast<float>(i) / static_cast<float>(n);
    circle.emplace_back(std::cos(a), std::sin(a), 0.0f);  // Cocircular: degenerate supports.
  }
  for (auto* s : {&coplanar, &collinear, &huge, &dup, &cube, &sphere_surface, &circle}) sets.push_back(*s);
  for (int i = 0; i < count; ++i) {
    std::vector<glm::vec3> r;
    for (int j = 0; j < n; ++j) r.emplace_back(u(rng), 0.3f * u(rng), 2.0f * u(rng));
    sets.push_back(r);
  }
  return sets;
}

TEST(Sphere, WelzlIsMinimalAgainstBruteForce) {
  std::mt19937 rng(11);
  for (int n : {1, 2, 3, 4, 5, 8, 13, 24}) {
    for (const auto& pts : test_sets(rng, n, 20 / cullkit::test::sanitizer_divisor() + 1)) {
      const Sphere s = cullkit::sphere_from_points_welzl(pts);
      ASSERT_FALSE(s.empty());
      for (const auto& p : pts) ASSERT_TRUE(cullkit::contains(s, p)) << "n=" << n;
      const double ref = brute_min_radius(pts);
      const double scale = 1.0 + std::abs(pts[0].x) + std::abs(pts[0].y) + std::abs(pts[0].z);
      EXPECT_NEAR(s.radius, ref, 1e-5 * ref + 4e-7 * scale) << "n=" << n;
    }
  }
}

TEST(Sphere, RitterContainsAllAndIsNearMinimal) {
  std::mt19937 rng(12);
  double worst = 1.0;
  for (int n : {1, 2, 7, 100, 5000}) {
    for (const auto& pts : test_sets(rng, n, 10)) {
      const Sphere fast = cullkit::sphere_from_points_ritter(pts);
      const Sphere best = cullkit::sphere_from_points_welzl(pts);
      for (const auto& p : pts) ASSERT_TRUE(cullkit::contains(fast, p));
      for (const auto& p : pts) ASSERT_TRUE(cullkit::contains(best, p));
      // Welzl is minimal, so never larger than Ritter beyond padding; Ritter within 15%.
      const float scale = 1e-6f * (1.0f + glm::length(pts[0]));
      EXPECT_LE(best.radius, fast.radius * (1 + 1e-5f) + scale);
      EXPECT_LE(fast.radius, best.radius * 1.15f + scale);
      if (best.radius > 0) worst = std::max(worst, double(fast.radius / best.radius));
    }
  }
  RecordProperty("ritter_worst_ratio", std::to_string(worst));
  std::printf("Ritter / Welzl radius, worst case: %.4f\n", worst);
}

TEST(Sphere, LargeSetsWelzlStaysMinimal) {
  // For a dense sampling of a known sphere, the minimal ball is the sphere itself.
  std::mt19937 rng(13);
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::vector<glm::vec3> pts;
  const int n = 200000 / cullkit::test::sanitizer_divisor();
  for (int i = 0; i < n; ++i)
    pts.push_back(glm::vec3(-3, 1, 2) + 7.0f * glm::normalize(glm::vec3(g(rng), g(rng), g(rng))));
  const Sphere s = cullkit::sphere_from_points_welzl(pts);
  EXPECT_NEAR(s.radius, 7.0f, 1e-3f);
  EXPECT_NEAR(glm::length(s.center - glm::vec3(-3, 1, 2)), 0.0f, 1e-2f);
  for (const auto& p : pts) ASSERT_TRUE(cullkit::contains(s, p));
}

TEST(Sphere, LargeDegenerateSetsHaveKnownMinimalBalls) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const int n = 100000 / cullkit::test::sanitizer_divisor();
  std::vector<glm::vec3> circle, segment, dup;
  for (int i = 0; i < n; ++i) {
    const float a = 6.2831853f * u(rng);
    circle.emplace_back(2 + 5 * std::cos(a), -1.0f, 3 + 5 * std::sin(a));  // Coplanar, cocircular.
    segment.push_back(glm::vec3(1, 2, 3) + u(rng) * glm::vec3(6, -8, 0));  // Collinear, length 10.
    dup.emplace_back(7.0f, 7.0f, 7.0f);
  }
  segment.push_back(glm::vec3(1, 2, 3));
  segment.push_back(glm::vec3(7, -6, 3));
  for (auto* build : {&cullkit::sphere_from_points_welzl}) {
    const Sphere c = (*build)(circle);
    EXPECT_NEAR(c.radius, 5.0f, 1e-3f);
    const Sphere s = (*build)(segment);
    EXPECT_NEAR(s.radius, 5.0f, 1e-4f);
    EXPECT_NEAR(glm::length(s.center - glm::vec3(4, -2, 3)), 0.0f, 1e-4f);
    const Sphere d = (*build)(dup);
    EXPECT_LE(d.radius, 1e-5f);
    for (const auto* pts : {&circle, &segment, &dup}) {
      const Sphere b = (*build)(*pts);
      for (const auto& p : *pts) ASSERT_TRUE(cullkit::contains(b, p));
    }
  }
  for (const auto* pts : {&circle, &segment, &dup}) {
    const Sphere r = cullkit::sphere_from_points_ritter(*pts);
    for (const auto& p : *pts) ASSERT_TRUE(cullkit::contains(r, p));
  }
}

TEST(Sphere, NonFiniteAndEmpty) {
  EXPECT_TRUE(cullkit::sphere_from_points_ritter({}).empty());
  EXPECT_TRUE(cullkit::sphere_from_points_welzl({}).empty());
  const std::vector<glm::vec3> bad = {glm::vec3(0), glm::vec3(1, std::nanf(""), 0)};
  EXPECT_TRUE(cullkit::sphere_from_points_ritter(bad).empty());
  EXPECT_TRUE(cullkit::sphere_from_points_welzl(bad).empty());
  const std::vector<glm::vec3> inf = {glm::vec3(0), glm::vec3(std::numeric_limits<float>::infinity())};
  EXPECT_TRUE(cullkit::sphere_from_points_welzl(inf).empty());
  EXPECT_FALSE(cullkit::contains(Sphere{}, glm::vec3(0)));
  EXPECT_TRUE(cullkit::to_aabb(Sphere{}).empty());
}

TEST(Sphere, MergeOfTwoIsExactAndEncloses) {
  std::mt19937 rng(14);
  std::uniform_real_distribution<float> u(-5.0f, 5.0f);
  std::normal_distribution<float> g(0.0f, 1.0f);
  for (int iter = 0; iter < 3000; ++iter) {
    const Sphere a{glm::vec3(u(rng), u(rng), u(rng)), std::abs(u(rng))};
    Sphere b{glm::vec3(u(rng), u(rng), u(rng)), std::abs(u(rng))};
    if (iter % 5 == 0) b.center = a.center + 0.1f * (b.center - a.center);  // Often nested.
    const Sphere m = cullkit::merge(a, b);
    // Minimal radius in double: max(ra, rb) when nested, else (d + ra + rb) / 2.
    const double d = glm::length(glm::dvec3(a.center) - glm::dvec3(b.center));
    double ref = 0.5 * (d + a.radius + b.radius);
    if (d + b.radius <= a.radius) ref = a.radius;
    if (d + a.radius <= b.radius) ref = b.radius;
    EXPECT_NEAR(m.radius, ref, 1e-5 * (1.0 + ref));
    for (int s = 0; s < 20; ++s) {
      const glm::vec3 dir = glm::normalize(glm::vec3(g(rng), g(rng), g(rng)));
      for (const Sphere& src : {a, b}) {
        const glm::vec3 p = src.center + dir * src.radius;
        EXPECT_LE(glm::length(p - m.center), m.radius * (1 + 1e-5f) + 1e-5f);
      }
    }
  }
  const Sphere a{glm::vec3(1), 2.0f};
  EXPECT_EQ(cullkit::merge(a, Sphere{}).radius, 2.0f);
  EXPECT_EQ(cullkit::merge(Sphere{}, a).radius, 2.0f);
  std::vector<Sphere> many;
  for (int i = 0; i < 50; ++i) many.push_back(Sphere{glm::vec3(u(rng), u(rng), u(rng)), std::abs(u(rng))});
  const Sphere all = cullkit::merge(many);
  for (const auto& s : many)
    EXPECT_LE(glm::length(s.center - all.center) + s.radius, all.radius * (1 + 1e-5f));
}

glm::mat4 random_affine(std::mt19937& rng, int kind) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  glm::vec4 q = glm::normalize(glm::vec4(u(rng), u(rng), u(rng), u(rng)));
  const float x = q.x, y = q.y, z = q.z, w = q.w;
  glm::mat3 r(1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y), 2 * (x * y - w * z),
              1 - 2 * (x * x + z * z), 2 * (y * z + w * x), 2 * (x * z + w * y), 2 * (y * z - w * x),
              1 - 2 * (x * x + y * y));
  glm::mat3 lin = r;
  if (kind == 1)
    lin =
        r * glm::mat3(glm::vec3(0.3f + std::abs(u(rng)), 0, 0), glm::vec3(0, 2.0f, 0), glm::vec3(0, 0, 0.7f));
  if (kind == 2)
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) lin[c][k] = 2.0f * u(rng);
  if (kind == 3) lin = r * 2.5f;
  glm::mat4 m(lin);
  m[3] = glm::vec4(20.0f * u(rng), 20.0f * u(rng), 20.0f * u(rng), 1.0f);
  return m;
}

TEST(Sphere, TransformEnclosesMappedBall) {
  std::mt19937 rng(15);
  std::uniform_real_distribution<float> u(-5.0f, 5.0f);
  std::normal_distribution<float> g(0.0f, 1.0f);
  for (int iter = 0; iter < 2000; ++iter) {
    const Sphere s{glm::vec3(u(rng), u(rng), u(rng)), std::abs(u(rng))};
    const int kind = iter % 4;
    const glm::mat4 m = random_affine(rng, kind);
    const Sphere t = cullkit::transform(s, m);
    double max_d = 0.0;
    for (int k = 0; k < 200; ++k) {
      const glm::dvec3 dir = glm::normalize(glm::dvec3(g(rng), g(rng), g(rng)));
      const glm::dvec3 p = glm::dvec3(s.center) + dir * double(s.radius);
      const glm::dvec3 q(glm::dmat4(m) * glm::dvec4(p, 1.0));
      max_d = std::max(max_d, glm::length(q - glm::dvec3(t.center)));
    }
    EXPECT_LE(max_d, t.radius) << "kind " << kind;
    if (kind == 0) {
      EXPECT_NEAR(t.radius, s.radius, 1e-5f * (1 + s.radius) + 1e-4f);  // Rigid: same radius.
    }
    if (kind == 3) {
      EXPECT_NEAR(t.radius, 2.5f * s.radius, 1e-5f * (1 + s.radius) + 1e-4f);  // Uniform scale.
    }
  }
}

TEST(Sphere, OverlapsMatchesDoubleReference) {
  std::mt19937 rng(16);
  std::uniform_real_distribution<float> u(-5.0f, 5.0f);
  int hits = 0;
  for (int iter = 0; iter < 20000; ++iter) {
    const Sphere a{glm::vec3(u(rng), u(rng), u(rng)), std::abs(u(rng)) * 0.5f};
    const Sphere b{glm::vec3(u(rng), u(rng), u(rng)), std::abs(u(rng)) * 0.5f};
    const double d = glm::length(glm::dvec3(a.center) - glm::dvec3(b.center));
    const double margin = d - a.radius - b.radius;
    if (std::abs(margin) > 1e-5) {
      ASSERT_EQ(cullkit::overlaps(a, b), margin < 0);
      hits += margin < 0;
    }
    glm::vec3 lo(u(rng), u(rng), u(rng));
    const cullkit::Aabb box{lo, lo + glm::abs(glm::vec3(u(rng), u(rng), u(rng)))};
    const glm::dvec3 q = glm::clamp(glm::dvec3(a.center), glm::dvec3(box.min), glm::dvec3(box.max));
    const double dist = glm::length(glm::dvec3(a.center) - q) - a.radius;
    if (std::abs(dist) > 1e-5) {
      ASSERT_EQ(cullkit::overlaps(a, box), dist < 0);
    }
    const cullkit::Aabb sb = cullkit::to_aabb(a);
    EXPECT_EQ(sb.max.x, a.center.x + a.radius);
    EXPECT_EQ(sb.min.y, a.center.y - a.radius);
  }
  EXPECT_GT(hits, 100);
  // Touching balls count as overlapping (closed balls).
  EXPECT_TRUE(cullkit::overlaps(Sphere{glm::vec3(0), 1.0f}, Sphere{glm::vec3(2, 0, 0), 1.0f}));
  EXPECT_TRUE(
      cullkit::overlaps(Sphere{glm::vec3(0), 1.0f}, cullkit::Aabb{glm::vec3(1, -1, -1), glm::vec3(2)}));
}

}  // namespace
