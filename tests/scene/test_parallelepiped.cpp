// padded_image(): the padded parallelepiped holds every point of the box as a float transform
// places it (rotations, non-uniform scales, mirrors and shears, far from the origin, flat boxes),
// the pad stays tiny, and degenerate input is refused.
#include <cullkit/scene/obb.hpp>
#include <cullkit/scene/parallelepiped.hpp>

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include <cmath>
#include <limits>
#include <random>

namespace cullkit {
namespace {

glm::mat3 random_rotation(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  return glm::mat3_cast(glm::normalize(glm::quat(u(rng), u(rng), u(rng), u(rng))));
}

// Rotation x non-uniform scale (sometimes mirrored) x rotation (a shear in general), translated
// up to 1e5 away from the origin.
glm::mat4 random_world(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const glm::vec3 scale(std::pow(10.0f, 1.5f * u(rng)), std::pow(10.0f, 1.5f * u(rng)),
                        std::pow(10.0f, 1.5f * u(rng)));
  glm::mat3 a = random_rotation(rng) * glm::mat3(glm::scale(glm::mat4(1.0f), scale)) * random_rotation(rng);
  if (u(rng) > 0.6f) a[0] = -a[0];
  glm::mat4 m(a);
  m[3] = glm::vec4(glm::vec3(u(rng), u(rng), u(rng)) * std::pow(10.0f, 5.0f * std::fabs(u(rng))), 1.0f);
  return m;
}

Obb random_obb(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  Obb b;
  b.center = glm::vec3(u(rng), u(rng), u(rng)) * std::pow(10.0f, 4.0f * std::fabs(u(rng)));
  b.axes = random_rotation(rng);
  b.half_extents = glm::vec3(std::fabs(u(rng)), std::fabs(u(rng)), std::fabs(u(rng))) * 3.0f;
  if (u(rng) > 0.5f) b.half_extents[static_cast<int>((u(rng) + 1.0f) * 1.49f)] = 0.0f;  // flat
  return b;
}

TEST(Parallelepiped, HoldsEveryFloatTransformedPointOfTheBox) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  int checked = 0, refused = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Obb local = random_obb(rng);
    const glm::mat4 world = random_world(rng);
    const std::optional<Parallelepiped> box = padded_image(local, world);
    if (!box) {  // too sheared (scales up to 1000:1 between two rotations)
      ++refused;
      continue;
    }
    for (int i = 0; i < 20; ++i) {
      // Points of the box (corners, faces and inside), in float as a mesh stores them.
      glm::vec3 t(u(rng), u(rng), u(rng));
      if (i < 8) t = glm::vec3(i & 1 ? 1.0f : -1.0f, i & 2 ? 1.0f : -1.0f, i & 4 ? 1.0f : -1.0f);
      const glm::vec3 p = local.center + local.axes * (t * local.half_extents);
      if (!contains(local, p)) continue;  // rounded out of the box: not a point of it
      const glm::vec3 placed = glm::vec3(world * glm::vec4(p, 1.0f));
      ASSERT_TRUE(contains(*box, glm::dvec3(placed))) << "trial " << trial << " point " << i;
      ++checked;
    }
  }
  EXPECT_GT(checked, 15000);
  EXPECT_LT(refused, 200);
}

TEST(Parallelepiped, AxisAlignedBoxesAndThePadIsTiny) {
  const Aabb local{glm::vec3(-1.0f, 2.0f, 3.0f), glm::vec3(4.0f, 2.0f, 9.0f)};  // flat in y
  const glm::mat4 world = glm::translate(glm::mat4(1.0f), glm::vec3(1000.0f, 0.0f, -50.0f)) *
                          glm::rotate(glm::mat4(1.0f), 0.7f, glm::vec3(0.0f, 0.0f, 1.0f));
  const std::optional<Parallelepiped> box = padded_image(local, world);
  ASSERT_TRUE(box.has_value());
  for (int i = 0; i < 8; ++i) {
    const glm::vec3 corner(i & 1 ? local.max.x : local.min.x, i & 2 ? local.max.y : local.min.y,
                           i & 4 ? local.max.z : local.min.z);
    EXPECT_TRUE(contains(*box, glm::dvec3(glm::vec3(world * glm::vec4(corner, 1.0f)))));
  }
  // Half edges 2.5, 0 and 3 (rotated), each lengthened by sqrt(3) 2^-18 of the magnitudes
  // (about 1010 here): 0.0067.
  EXPECT_NEAR(glm::length(box->half_edges[0]), 2.5, 1e-2);
  EXPECT_LT(glm::length(box->half_edges[1]), 1e-2);
  EXPECT_GT(glm::length(box->half_edges[1]), 0.0);
  EXPECT_NEAR(glm::length(box->half_edges[2]), 3.0, 1e-2);
  // A point a twentieth outside is outside.
  EXPECT_FALSE(contains(*box, glm::dvec3(glm::vec3(world * glm::vec4(4.05f, 2.0f, 5.0f, 1.0f)))));
}

TEST(Parallelepiped, DegenerateInputIsRefused) {
  Obb local;
  local.half_extents = glm::vec3(1.0f);
  EXPECT_TRUE(padded_image(local, glm::mat4(1.0f)).has_value());
  EXPECT_FALSE(padded_image(Obb{}, glm::mat4(1.0f)).has_value());  // empty
  EXPECT_FALSE(padded_image(local, glm::mat4(0.0f)).has_value());  // singular
  glm::mat4 flat(1.0f);
  flat[2] = glm::vec4(0.0f);
  EXPECT_FALSE(padded_image(local, flat).has_value());
  glm::mat4 nan(1.0f);
  nan[3].x = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(padded_image(local, nan).has_value());
  glm::mat4 sheared(1.0f);
  sheared[1] = glm::vec4(1.0f, 1e-4f, 0.0f, 0.0f);  // y axis nearly along x
  EXPECT_FALSE(padded_image(local, sheared).has_value());
  EXPECT_FALSE(padded_image(Aabb{}, glm::mat4(1.0f)).has_value());
  EXPECT_FALSE(contains(Parallelepiped{}, glm::dvec3(0.0)));  // zero edges: singular
}

}  // namespace
}  // namespace cullkit
