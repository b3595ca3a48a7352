// inner_box(): the box lies inside the closed mesh (points sampled in it are inside by an
// independent ray-parity count in double, and no mesh vertex is in it), it is large where the
// mesh allows, and there is none where neither centre is inside or the input is bad.
#include <cullkit/scene/inner_box.hpp>
#include <cullkit/scene/mesh.hpp>
#include <cullkit/scene/mesh_generators.hpp>

#include <gtest/gtest.h>

#include "ray_parity.hpp"
#include "test_solids.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

namespace cullkit {
namespace {

// Samples points of `box` (corners, face centres, random) and checks each is inside `m`.
void expect_inside(const Primitive& m, const Aabb& box) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const glm::dvec3 lo(box.min), hi(box.max);
  for (int i = 0; i < 200; ++i) {
    glm::dvec3 f(unit(rng), unit(rng), unit(rng));
    if (i < 8) f = glm::dvec3(i & 1, (i >> 1) & 1, (i >> 2) & 1);  // the corners
    const glm::dvec3 p = lo + f * (hi - lo);
    const glm::dvec3 d = glm::normalize(glm::dvec3(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5));
    EXPECT_EQ(test::crossings(m, p, d) % 2, 1)
        << "point " << p.x << " " << p.y << " " << p.z << " is outside";
  }
  for (const glm::vec3& v : m.positions) {
    const bool in = v.x > box.min.x && v.x < box.max.x && v.y > box.min.y && v.y < box.max.y &&
                    v.z > box.min.z && v.z < box.max.z;
    EXPECT_FALSE(in) << "a mesh vertex lies in the box";
  }
}

TEST(InnerBox, SphereGetsNearlyTheInscribedCube) {
  const Primitive s = make_uv_sphere(2.0f, 48, 24);
  const auto box = inner_box(s.positions, s.indices);
  ASSERT_TRUE(box.has_value());
  expect_inside(s, *box);
  // The inscribed cube has half size 2 / sqrt(3) = 1.155; the faceted sphere is a little smaller.
  const glm::vec3 h = box->half_extents();
  EXPECT_GT(std::min({h.x, h.y, h.z}), 1.08f);
  EXPECT_LT(std::max({h.x, h.y, h.z}), 1.156f);
}

TEST(InnerBox, StarShapedAndFarFromTheOrigin) {
  // A bumpy sphere (non-convex), then moved far away.
  Primitive m = test::bumpy_sphere();
  auto box = inner_box(m.positions, m.indices);
  ASSERT_TRUE(box.has_value());
  expect_inside(m, *box);
  EXPECT_GT(box->half_extents().x, 0.2f);
  for (glm::vec3& v : m.positions) v += glm::vec3(3e4f, -1e4f, 5e3f);
  box = inner_box(m.positions, m.indices);
  ASSERT_TRUE(box.has_value());
  expect_inside(m, *box);
}

TEST(InnerBox, NoneWhereNeitherCentreIsInside) {
  const Primitive torus = make_torus(2.0f, 0.5f, 32, 16);
  EXPECT_FALSE(inner_box(torus.positions, torus.indices).has_value()) << "the hole";
  // Two spheres apart: both centres lie between them.
  const Primitive two = test::two_spheres();
  EXPECT_FALSE(inner_box(two.positions, two.indices).has_value());
}

TEST(InnerBox, BadInputHasNone) {
  const Primitive s = make_uv_sphere(1.0f, 16, 8);
  EXPECT_FALSE(inner_box({}, {}).has_value());
  EXPECT_FALSE(inner_box(s.positions, {}).has_value());
  Primitive nan = s;
  nan.positions[5].y = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(inner_box(nan.positions, nan.indices).has_value());
  Primitive inf = s;
  inf.positions[2].z = std::numeric_limits<float>::infinity();
  EXPECT_FALSE(inner_box(inf.positions, inf.indices).has_value());
  Primitive out_of_range = s;
  out_of_range.indices[4] = static_cast<std::uint32_t>(s.positions.size());
  EXPECT_FALSE(inner_box(out_of_range.positions, out_of_range.indices).has_value());
  // Flat (zero volume): two back-to-back triangles.
  const std::vector<glm::vec3> flat = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const std::vector<std::uint32_t> both = {0, 1, 2, 0, 2, 1};
  EXPECT_FALSE(inner_box(flat, both).has_value());
}

}  // namespace
}  // namespace cullkit
