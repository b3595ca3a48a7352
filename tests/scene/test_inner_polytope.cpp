// inner_polytope(): a closed convex mesh inside the closed input mesh (points sampled in it are
// inside by an independent ray-parity count in double, and no input vertex is in it), larger than
// the inner box on round shapes, accepted as a convex occluder, and none where neither centre is
// inside or the input is bad.
#include <cullkit/raster/occlusion_buffer.hpp>
#include <cullkit/scene/inner_box.hpp>
#include <cullkit/scene/inner_polytope.hpp>
#include <cullkit/scene/mesh.hpp>
#include <cullkit/scene/mesh_generators.hpp>

#include <gtest/gtest.h>

#include "ray_parity.hpp"
#include "test_solids.hpp"

#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <utility>

namespace cullkit {
namespace {

// Whether p lies strictly inside the convex mesh (behind every triangle's plane), in double.
bool strictly_inside(const InnerPolytope& q, const glm::dvec3& p) {
  for (std::size_t i = 0; i + 2 < q.indices.size(); i += 3) {
    const glm::dvec3 a(q.positions[q.indices[i]]), b(q.positions[q.indices[i + 1]]),
        c(q.positions[q.indices[i + 2]]);
    if (!(glm::dot(glm::cross(b - a, c - a), p - a) < 0.0)) return false;
  }
  return true;
}

// The polytope is a closed, outward, convex mesh: each directed edge once with its reverse once,
// positive volume, and every vertex on or behind every triangle's plane (to double rounding).
void expect_closed_convex(const InnerPolytope& q) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
  double volume = 0.0;
  for (std::size_t i = 0; i + 2 < q.indices.size(); i += 3) {
    const std::uint32_t t[3] = {q.indices[i], q.indices[i + 1], q.indices[i + 2]};
    for (int k = 0; k < 3; ++k) ++edges[{t[k], t[(k + 1) % 3]}];
    const glm::dvec3 a(q.positions[t[0]]), b(q.positions[t[1]]), c(q.positions[t[2]]);
    volume += glm::dot(a, glm::cross(b, c)) / 6.0;
    const glm::dvec3 n = glm::cross(b - a, c - a);
    EXPECT_GT(glm::length(n), 0.0) << "degenerate triangle";
    for (const glm::vec3& v : q.positions) {
      EXPECT_LE(glm::dot(n, glm::dvec3(v) - a), 1e-9 * glm::length(n) * (1.0 + glm::length(a)))
          << "not convex";
    }
  }
  for (const auto& [e, count] : edges) {
    EXPECT_EQ(count, 1);
    EXPECT_EQ(edges.count({e.second, e.first}), 1u) << "open edge";
  }
  EXPECT_GT(volume, 0.0) << "inside out";
}

// Samples points of the polytope (its vertices, and random convex combinations of them) and
// checks each is inside `m`; checks no vertex of `m` lies strictly inside the polytope.
void expect_inside(const Primitive& m, const InnerPolytope& q) {
  std::mt19937 rng(11);
  std::exponential_distribution<double> weight(1.0);
  std::uniform_real_distribution<double> unit(-0.5, 0.5);
  for (int i = 0; i < 240; ++i) {
    glm::dvec3 p(0.0);
    if (i < static_cast<int>(q.positions.size())) {
      p = glm::dvec3(q.positions[static_cast<std::size_t>(i)]);
    } else {
      double total = 0.0;
      for (const glm::vec3& v : q.positions) {
        const double w = weight(rng);
        p += w * glm::dvec3(v), total += w;
      }
      p /= total;
    }
    const glm::dvec3 d = glm::normalize(glm::dvec3(unit(rng), unit(rng), unit(rng)));
    EXPECT_EQ(test::crossings(m, p, d) % 2, 1)
        << "point " << p.x << " " << p.y << " " << p.z << " is outside";
  }
  for (const glm::vec3& v : m.positions)
    EXPECT_FALSE(strictly_inside(q, glm::dvec3(v))) << "a mesh vertex inside";
}

double surface_area(const std::vector<glm::vec3>& positions, const std::vector<std::uint32_t>& indices) {
  double area = 0.0;
  for (std::size_t i = 0; i + 2 < indices.size(); i += 3) {
    const glm::dvec3 a(positions[indices[i]]), b(positions[indices[i + 1]]), c(positions[indices[i + 2]]);
    area += 0.5 * glm::length(glm::cross(b - a, c - a));
  }
  return area;
}

TEST(InnerPolytope, SphereGetsACutCubeLargerThanItsInnerBox) {
  const Primitive s = make_uv_sphere(2.0f, 48, 24);
  const auto q = inner_polytope(s.positions, s.indices);
  ASSERT_TRUE(q.has_value());
  EXPECT_GT(q->corner_cut, 0.0f);
  EXPECT_EQ(q->positions.size(), 24u);
  EXPECT_EQ(q->indices.size(), 3u * 44u);
  expect_closed_convex(*q);
  expect_inside(s, *q);
  // Mean projected area (Cauchy: a quarter of the surface area): the ideal truncated cube in a
  // sphere has 1.29x its inscribed cube's; the faceted sphere's inner box is a little smaller.
  const auto box = inner_box(s.positions, s.indices);
  ASSERT_TRUE(box.has_value());
  const glm::vec3 e = box->max - box->min;
  const double box_area = 2.0 * (double(e.x) * e.y + double(e.y) * e.z + double(e.z) * e.x);
  EXPECT_GT(surface_area(q->positions, q->indices), 1.2 * box_area);
  EXPECT_LT(surface_area(q->positions, q->indices), 4.0 * 3.14159266 * 4.0) << "larger than the sphere";
  // One plane per face: six octagons, eight corner triangles.
  std::vector<glm::vec3> vertices;
  std::vector<std::uint32_t> planes;
  ASSERT_TRUE(build_convex_occluder(q->positions, q->indices, vertices, planes));
  EXPECT_EQ(planes.size(), 3u * 14u);
}

TEST(InnerPolytope, BoxGetsItselfUncut) {
  const Primitive b = make_box(glm::vec3(3.0f, 1.0f, 0.5f));
  const auto q = inner_polytope(b.positions, b.indices);
  ASSERT_TRUE(q.has_value());
  EXPECT_EQ(q->corner_cut, 0.0f);
  EXPECT_EQ(q->positions.size(), 8u);
  expect_closed_convex(*q);
  for (const glm::vec3& v : q->positions) {
    EXPECT_NEAR(std::abs(v.x), 3.0f, 1e-4f);
    EXPECT_NEAR(std::abs(v.y), 1.0f, 1e-4f);
    EXPECT_NEAR(std::abs(v.z), 0.5f, 1e-4f);
    EXPECT_TRUE(std::abs(v.x) < 3.0f && std::abs(v.y) < 1.0f && std::abs(v.z) < 0.5f)
        << "inside, by the margin";
  }
}

TEST(InnerPolytope, StarShapedAndFarFromTheOrigin) {
  // A bumpy sphere (non-convex), then moved far away.
  Primitive m = test::bumpy_sphere();
  auto q = inner_polytope(m.positions, m.indices);
  ASSERT_TRUE(q.has_value());
  expect_closed_convex(*q);
  expect_inside(m, *q);
  for (glm::vec3& v : m.positions) v += glm::vec3(3e4f, -1e4f, 5e3f);
  q = inner_polytope(m.positions, m.indices);
  ASSERT_TRUE(q.has_value());
  expect_inside(m, *q);
}

TEST(InnerPolytope, NoneWhereNeitherCentreIsInside) {
  const Primitive torus = make_torus(2.0f, 0.5f, 32, 16);
  EXPECT_FALSE(inner_polytope(torus.positions, torus.indices).has_value()) << "the hole";
  const Primitive two = test::two_spheres();
  EXPECT_FALSE(inner_polytope(two.positions, two.indices).has_value());
}

TEST(InnerPolytope, BadInputHasNone) {
  const Primitive s = make_uv_sphere(1.0f, 16, 8);
  EXPECT_FALSE(inner_polytope({}, {}).has_value());
  EXPECT_FALSE(inner_polytope(s.positions, {}).has_value());
  Primitive nan = s;
  nan.positions[5].y = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(inner_polytope(nan.positions, nan.indices).has_value());
  Primitive inf = s;
  inf.positions[2].z = std::numeric_limits<float>::infinity();
  EXPECT_FALSE(inner_polytope(inf.positions, inf.indices).has_value());
  Primitive out_of_range = s;
  out_of_range.indices[4] = static_cast<std::uint32_t>(s.positions.size());
  EXPECT_FALSE(inner_polytope(out_of_range.positions, out_of_range.indices).has_value());
  const std::vector<glm::vec3> flat = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const std::vector<std::uint32_t> both = {0, 1, 2, 0, 2, 1};
  EXPECT_FALSE(inner_polytope(flat, both).has_value());
}

}  // namespace
}  // namespace cullkit
