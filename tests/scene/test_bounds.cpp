// The three volumes together: construction encloses every point, transformation encloses the
// transformed points, merging encloses both inputs, empty inputs are ignored.
#include <cullkit/scene/bounds.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace {

using cullkit::BoundingVolumes;

bool encloses(const BoundingVolumes& v, const glm::vec3& p, float tol) {
  const glm::vec3 ds = p - v.sphere.center;
  const bool in_sphere = std::sqrt(glm::dot(ds, ds)) <= v.sphere.radius + tol;
  const bool in_box =
      glm::all(glm::lessThanEqual(v.aabb.min - tol, p)) && glm::all(glm::lessThanEqual(p, v.aabb.max + tol));
  const glm::vec3 d = p - v.obb.center;
  bool in_obb = true;
  for (int k = 0; k < 3; ++k) in_obb &= std::abs(glm::dot(d, v.obb.axes[k])) <= v.obb.half_extents[k] + tol;
  return in_sphere && in_box && in_obb;
}

std::vector<glm::vec3> cloud(std::mt19937& rng, int n, glm::vec3 offset) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<glm::vec3> pts;
  for (int i = 0; i < n; ++i) pts.push_back(offset + glm::vec3(3 * u(rng), u(rng), 0.2f * u(rng)));
  return pts;
}

TEST(BoundingVolumes, ConstructionEnclosesExactly) {
  std::mt19937 rng(61);
  for (int n : {1, 3, 10, 1000, 20000}) {
    const auto pts = cloud(rng, n, glm::vec3(n % 7, 2, -3));
    const BoundingVolumes v = cullkit::bounding_volumes(pts);
    ASSERT_FALSE(v.empty());
    for (const auto& p : pts) {
      ASSERT_TRUE(cullkit::contains(v.aabb, p));
      ASSERT_TRUE(cullkit::contains(v.sphere, p));
      ASSERT_TRUE(cullkit::contains(v.obb, p));
    }
    // The OBB is never worse than the AABB, the sphere never worse than the AABB's sphere.
    EXPECT_LE(v.obb.volume(), v.aabb.volume() * 1.0001f + 1e-6f);
    EXPECT_LE(v.sphere.radius, glm::length(v.aabb.half_extents()) * 1.0001f + 1e-6f);
  }
  EXPECT_TRUE(cullkit::bounding_volumes({}).empty());
}

TEST(BoundingVolumes, TransformEnclosesTransformedPoints) {
  std::mt19937 rng(62);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int iter = 0; iter < 200; ++iter) {
    const auto pts = cloud(rng, 50, glm::vec3(u(rng), u(rng), u(rng)));
    const BoundingVolumes v = cullkit::bounding_volumes(pts);
    glm::mat4 m(1.0f);
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 3; ++r) m[c][r] = (c == r ? 1.0f : 0.0f) + 0.8f * u(rng);
    const BoundingVolumes t = cullkit::transform(v, m);
    for (const auto& p : pts) {
      const glm::vec3 q(m * glm::vec4(p, 1.0f));
      ASSERT_TRUE(encloses(t, q, 1e-4f * (1 + glm::length(q)))) << iter;
    }
  }
  EXPECT_TRUE(cullkit::transform(BoundingVolumes{}, glm::mat4(1.0f)).empty());
}

TEST(BoundingVolumes, MergeEnclosesBothAndIgnoresEmpty) {
  std::mt19937 rng(63);
  std::uniform_real_distribution<float> u(-5.0f, 5.0f);
  for (int iter = 0; iter < 200; ++iter) {
    const auto pa = cloud(rng, 30, glm::vec3(u(rng), u(rng), u(rng)));
    const auto pb = cloud(rng, 30, glm::vec3(u(rng), u(rng), u(rng)));
    const BoundingVolumes a = cullkit::bounding_volumes(pa);
    const BoundingVolumes b = cullkit::bounding_volumes(pb);
    const BoundingVolumes m = cullkit::merge(a, b);
    for (const auto* pts : {&pa, &pb})
      for (const auto& p : *pts) ASSERT_TRUE(encloses(m, p, 1e-5f)) << iter;
    const BoundingVolumes ae = cullkit::merge(a, BoundingVolumes{});
    EXPECT_EQ(ae.sphere.radius, a.sphere.radius);
    EXPECT_EQ(ae.obb.half_extents, a.obb.half_extents);
    const BoundingVolumes ea = cullkit::merge(BoundingVolumes{}, a);
    EXPECT_EQ(ea.aabb.min, a.aabb.min);
  }
}

}  // namespace
