// Watertight ray-triangle intersection: closed meshes are never leaked through, even for rays
// through shared vertices and edges; hits agree with a double-precision reference elsewhere.
#include <cullkit/scene/triangle.hpp>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "test_data.hpp"

namespace {

using cullkit::Ray;
using cullkit::TriangleHit;

struct Mesh {
  std::vector<glm::vec3> v;
  std::vector<std::array<int, 3>> f;
};

// A UV sphere with shared vertices (poles shared by a fan), jittered so nothing is symmetric.
Mesh uv_sphere(std::mt19937& rng, int rings, int segs) {
  std::uniform_real_distribution<float> j(0.9f, 1.1f);
  Mesh m;
  m.v.emplace_back(0, 0, 1);
  for (int r = 1; r < rings; ++r)
    for (int s = 0; s < segs; ++s) {
      const float th = 3.14159265f * r / rings, ph = 6.2831853f * s / segs;
      m.v.push_back(j(rng) *
                    glm::vec3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)));
    }
  m.v.emplace_back(0, 0, -1);
  const int last = static_cast<int>(m.v.size()) - 1;
  auto idx = [&](int r, int s) { return 1 + (r - 1) * segs + (s % segs); };
  for (int s = 0; s < segs; ++s) m.f.push_back({0, idx(1, s), idx(1, s + 1)});
  for (int r = 1; r + 1 < rings; ++r)
    for (int s = 0; s < segs; ++s) {
      m.f.push_back({idx(r, s), idx(r + 1, s), idx(r + 1, s + 1)});
      m.f.push_back({idx(r, s), idx(r + 1, s + 1), idx(r, s + 1)});
    }
  for (int s = 0; s < segs; ++s) m.f.push_back({last, idx(rings - 1, s + 1), idx(rings - 1, s)});
  return m;
}

int count_hits(const Mesh& m, const Ray& ray) {
  int hits = 0;
  for (const auto& f : m.f) {
    TriangleHit h{};
    if (cullkit::intersect_triangle(ray, m.v[f[0]], m.v[f[1]], m.v[f[2]], h)) {
      ++hits;
      EXPECT_FALSE(std::isnan(h.t) || std::isnan(h.u) || std::isnan(h.v));
    }
  }
  return hits;
}

TEST(Triangle, ClosedMeshNeverLeaksThroughEdgesOrVertices) {
  std::mt19937 rng(51);
  const Mesh m = uv_sphere(rng, 12, 17);
  std::uniform_real_distribution<float> u(-0.2f, 0.2f);
  const int rays = 4000 / cullkit::test::sanitizer_divisor();
  int aimed = 0;
  for (int i = 0; i < rays; ++i) {
    const glm::vec3 origin(u(rng), u(rng), u(rng));  // Inside the mesh.
    // Aim exactly at a vertex, at a point on an edge, or anywhere.
    glm::vec3 target;
    const auto& f = m.f[static_cast<std::size_t>(rng() % m.f.size())];
    const int kind = i % 3;
    if (kind == 0) target = m.v[f[0]];
    if (kind == 1) {
      const float t = std::uniform_real_distribution<float>(0.0f, 1.0f)(rng);
      target = m.v[f[0]] + t * (m.v[f[1]] - m.v[f[0]]);
    }
    if (kind == 2) target = glm::vec3(u(rng), u(rng), u(rng)) * 10.0f + glm::vec3(0.01f);
    const Ray ray{origin, target - origin};
    const int hits = count_hits(m, ray);
    ASSERT_GE(hits, 1) << "ray " << i << " leaked (kind " << kind << ")";
    aimed += kind != 2;
  }
  EXPECT_GT(aimed, 100);
}

TEST(Triangle, PlanarGridRaysThroughSharedEdges) {
  // A grid of triangles in z = 0; rays straight down through every vertex and edge midpoint and
  // slanted rays through the same points must hit at least one triangle.
  const int n = 8;
  std::vector<glm::vec3> v;
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) v.emplace_back(0.37f * x, 0.29f * y, 0.0f);
  std::vector<std::array<int, 3>> f;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const int a = y * (n + 1) + x;
      f.push_back({a, a + 1, a + n + 2});
      f.push_back({a, a + n + 2, a + n + 1});
    }
  for (int y = 1; y < 2 * n; ++y)
    for (int x = 1; x < 2 * n; ++x) {
      const glm::vec3 p(0.37f * x * 0.5f, 0.29f * y * 0.5f, 0.0f);
      for (const glm::vec3& d :
           {glm::vec3(0, 0, -1), glm::vec3(0.3f, -0.2f, -1), glm::vec3(-0.7f, 0.1f, 1)}) {
        const Ray ray{p - 2.0f * d, d};
        int hits = 0;
        for (const auto& t : f) {
          TriangleHit h{};
          hits += cullkit::intersect_triangle(ray, v[t[0]], v[t[1]], v[t[2]], h);
        }
        ASSERT_GE(hits, 1) << x << "," << y;
      }
    }
}

// Möller-Trumbore in double as the reference away from edges.
bool ref_hit(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& a, const glm::dvec3& b,
             const glm::dvec3& c, double& t, double& u, double& v) {
  const glm::dvec3 e1 = b - a, e2 = c - a, p = glm::cross(d, e2);
  const double det = glm::dot(e1, p);
  if (std::abs(det) < 1e-300) return false;
  const glm::dvec3 s = o - a;
  u = glm::dot(s, p) / det;
  const glm::dvec3 q = glm::cross(s, e1);
  v = glm::dot(d, q) / det;
  t = glm::dot(e2, q) / det;
  return u >= 0 && v >= 0 && u + v <= 1;
}

TEST(Triangle, AgreesWithDoubleReferenceAwayFromEdges) {
  std::mt19937 rng(52);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  int hits = 0, checked = 0;
  for (int i = 0; i < 100000; ++i) {
    const glm::vec3 a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng)), c(u(rng), u(rng), u(rng));
    Ray ray{glm::vec3(u(rng), u(rng), u(rng)) * 3.0f, glm::vec3(u(rng), u(rng), u(rng))};
    if (i % 2 == 0)
      ray.direction = (a + b + c) / 3.0f + 0.5f * glm::vec3(u(rng), u(rng), u(rng)) - ray.origin;
    if (i % 5 == 0) ray.tmax = std::abs(u(rng));
    double t = 0, bu = -1, bv = -1;
    const bool in = ref_hit(glm::dvec3(ray.origin), glm::dvec3(ray.direction), glm::dvec3(a), glm::dvec3(b),
                            glm::dvec3(c), t, bu, bv);
    TriangleHit h{};
    const bool got = cullkit::intersect_triangle(ray, a, b, c, h);
    const double margin = std::min({bu, bv, 1 - bu - bv});
    const double tmargin = std::min(std::abs(t - ray.tmin), std::abs(t - ray.tmax));
    if (std::abs(margin) < 1e-4 || tmargin < 1e-4 * (1 + std::abs(t))) continue;  // Too close to call.
    ++checked;
    const bool ref = in && t >= ray.tmin && t <= ray.tmax;
    ASSERT_EQ(got, ref) << i;
    if (ref) {
      ++hits;
      EXPECT_NEAR(h.t, t, 1e-4 * (1 + std::abs(t)));
      EXPECT_NEAR(h.u, bu, 1e-4);
      EXPECT_NEAR(h.v, bv, 1e-4);
      // Both faces are hit: the reversed triangle gives the same t.
      TriangleHit back{};
      ASSERT_TRUE(cullkit::intersect_triangle(ray, a, c, b, back));
      EXPECT_NEAR(back.t, h.t, 1e-5 * (1 + std::abs(t)));
    }
  }
  EXPECT_GT(checked, 90000);
  EXPECT_GT(hits, 5000);
}

TEST(Triangle, DegenerateInputsNeverHitOrProduceNaN) {
  TriangleHit h{};
  const glm::vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_FALSE(cullkit::intersect_triangle(Ray{glm::vec3(0.2f, 0.2f, 1), glm::vec3(0)}, a, b, c, h));
  EXPECT_FALSE(cullkit::intersect_triangle(Ray{glm::vec3(0.2f, 0.2f, 1), glm::vec3(0, 0, -1)}, a, a, a, h));
  EXPECT_FALSE(
      cullkit::intersect_triangle(Ray{glm::vec3(0.2f, 0.2f, 1), glm::vec3(0, 0, -1)}, a, b, 2.0f * b, h));
  EXPECT_FALSE(cullkit::intersect_triangle(Ray{glm::vec3(std::nanf("")), glm::vec3(0, 0, -1)}, a, b, c, h));
  EXPECT_FALSE(cullkit::intersect_triangle(Ray{glm::vec3(0.2f, 0.2f, 1), glm::vec3(std::nanf(""), 0, -1)}, a,
                                           b, c, h));
  // In-plane ray (edge-on): no hit.
  EXPECT_FALSE(cullkit::intersect_triangle(Ray{glm::vec3(-1, 0.2f, 0), glm::vec3(1, 0, 0)}, a, b, c, h));
  // Ordinary hit with barycentrics of vertex b and c.
  ASSERT_TRUE(cullkit::intersect_triangle(Ray{glm::vec3(0.25f, 0.5f, 2), glm::vec3(0, 0, -1)}, a, b, c, h));
  EXPECT_NEAR(h.t, 2.0f, 1e-6f);
  EXPECT_NEAR(h.u, 0.25f, 1e-6f);
  EXPECT_NEAR(h.v, 0.5f, 1e-6f);
  // Huge coordinates.
  const glm::vec3 o(1e7f, 1e7f, 0);
  ASSERT_TRUE(cullkit::intersect_triangle(Ray{o + glm::vec3(2, 2, 10), glm::vec3(0, 0, -1)}, o,
                                          o + glm::vec3(8, 0, 0), o + glm::vec3(0, 8, 0), h));
  EXPECT_NEAR(h.t, 10.0f, 1e-3f);
}

}  // namespace
