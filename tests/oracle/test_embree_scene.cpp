// EmbreeScene: known hits on hand-made geometry, packets equal single rays, bad input refused.
#include <cullkit/oracle/embree_scene.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

namespace {

using cullkit::EmbreeScene;
using cullkit::OracleHit;
using cullkit::Ray;

// Unit cube [-1,1]^3 as 12 triangles, counter-clockwise outward.
void make_cube(std::vector<glm::vec3>& p, std::vector<std::uint32_t>& idx,
               glm::vec3 offset = glm::vec3(0.0f)) {
  const auto base = static_cast<std::uint32_t>(p.size());
  for (int i = 0; i < 8; ++i) {
    p.push_back(offset + glm::vec3((i & 1) ? 1.0f : -1.0f, (i & 2) ? 1.0f : -1.0f, (i & 4) ? 1.0f : -1.0f));
  }
  const std::uint32_t quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                     {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    for (std::uint32_t k : {q[0], q[1], q[2], q[0], q[2], q[3]}) idx.push_back(base + k);
  }
}

TEST(EmbreeScene, SingleTriangleHitHasExactParameters) {
  const std::vector<glm::vec3> p = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const std::vector<std::uint32_t> idx = {0, 1, 2};
  const EmbreeScene scene = EmbreeScene::from_triangles(p, idx);
  ASSERT_EQ(scene.triangle_count(), 1u);
  Ray r;
  r.origin = {0.25f, 0.5f, 2.0f};
  r.direction = {0.0f, 0.0f, -1.0f};
  const OracleHit h = scene.intersect(r);
  ASSERT_TRUE(h.hit());
  EXPECT_EQ(h.triangle, 0u);
  EXPECT_NEAR(h.t, 2.0f, 1e-6f);
  EXPECT_NEAR(h.u, 0.25f, 1e-6f);
  EXPECT_NEAR(h.v, 0.5f, 1e-6f);
  EXPECT_GT(std::abs(h.normal.z), 0.0f);
  EXPECT_TRUE(scene.occluded(r));
  // Back face is hit too.
  r.origin.z = -2.0f;
  r.direction.z = 1.0f;
  EXPECT_TRUE(scene.intersect(r).hit());
  // tmax before the triangle: miss.
  r.tmax = 1.5f;
  EXPECT_FALSE(scene.intersect(r).hit());
  EXPECT_FALSE(scene.occluded(r));
  const cullkit::TriangleRef ref = scene.triangle_ref(0);
  EXPECT_EQ(ref.node, cullkit::invalid_node);
  EXPECT_EQ(ref.local_triangle, 0u);
}

TEST(EmbreeScene, RaysFromInsideACubeHitTheNearestFace) {
  std::vector<glm::vec3> p;
  std::vector<std::uint32_t> idx;
  make_cube(p, idx);
  make_cube(p, idx, glm::vec3(10.0f, 0.0f, 0.0f));
  const EmbreeScene scene = EmbreeScene::from_triangles(p, idx);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-0.9f, 0.9f);
  std::normal_distribution<float> n(0.0f, 1.0f);
  for (int i = 0; i < 2000; ++i) {
    Ray r;
    r.origin = {u(rng), u(rng), u(rng)};
    r.direction = {n(rng), n(rng), n(rng)};
    const OracleHit h = scene.intersect(r);
    ASSERT_TRUE(h.hit());
    ASSERT_LT(h.triangle, 12u) << "the first cube is hit before the second";
    const glm::vec3 x = r.origin + h.t * r.direction;
    const float m = std::max({std::abs(x.x), std::abs(x.y), std::abs(x.z)});
    EXPECT_NEAR(m, 1.0f, 1e-4f);
  }
}

TEST(EmbreeScene, PacketsEqualSingleRays) {
  std::vector<glm::vec3> p;
  std::vector<std::uint32_t> idx;
  for (int i = 0; i < 20; ++i)
    make_cube(p, idx, glm::vec3(3.0f * static_cast<float>(i % 5), 3.0f * static_cast<float>(i / 5), 0.0f));
  const EmbreeScene scene = EmbreeScene::from_triangles(p, idx);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-5.0f, 20.0f);
  std::normal_distribution<float> n(0.0f, 1.0f);
  std::vector<Ray> rays(1237);  // not a multiple of 8 or 16
  for (Ray& r : rays) {
    r.origin = {u(rng), u(rng), u(rng) * 0.3f};
    r.direction = {n(rng), n(rng), n(rng)};
  }
  rays[5].origin.x = std::numeric_limits<float>::quiet_NaN();  // inactive lane
  std::vector<OracleHit> h8(rays.size()), h16(rays.size());
  scene.intersect8(rays, h8);
  scene.intersect16(rays, h16);
  std::size_t hits = 0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const OracleHit h1 = scene.intersect(rays[i]);
    hits += h1.hit() ? 1 : 0;
    ASSERT_EQ(h1.triangle, h8[i].triangle) << i;
    ASSERT_EQ(h1.triangle, h16[i].triangle) << i;
    if (h1.hit()) {
      EXPECT_FLOAT_EQ(h1.t, h8[i].t);
      EXPECT_FLOAT_EQ(h1.t, h16[i].t);
    }
  }
  EXPECT_FALSE(h8[5].hit());
  EXPECT_GT(hits, rays.size() / 10) << "the test must exercise hits";
  std::vector<OracleHit> wrong(3);
  EXPECT_THROW(scene.intersect8(rays, wrong), std::invalid_argument);
}

TEST(EmbreeScene, EmptySceneMissesEverything) {
  const EmbreeScene scene = EmbreeScene::from_triangles({}, {});
  EXPECT_EQ(scene.triangle_count(), 0u);
  Ray r;
  EXPECT_FALSE(scene.intersect(r).hit());
  EXPECT_FALSE(scene.occluded(r));
  std::vector<Ray> rays(9);
  std::vector<OracleHit> hits(9);
  scene.intersect8(rays, hits);
  for (const OracleHit& h : hits) EXPECT_FALSE(h.hit());
}

TEST(EmbreeScene, BadRaysMissInsteadOfFailing) {
  const std::vector<glm::vec3> p = {{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}};
  const std::vector<std::uint32_t> idx = {0, 1, 2};
  const EmbreeScene scene = EmbreeScene::from_triangles(p, idx);
  Ray r;
  r.origin = {0, 0, 1};
  r.direction = {0, 0, 0};
  EXPECT_FALSE(scene.intersect(r).hit());
  r.direction = {0, 0, std::numeric_limits<float>::quiet_NaN()};
  EXPECT_FALSE(scene.intersect(r).hit());
  r.direction = {0, 0, -1};
  r.tmin = 2.0f;
  r.tmax = 1.0f;
  EXPECT_FALSE(scene.intersect(r).hit());
  EXPECT_FALSE(scene.occluded(r));
}

TEST(EmbreeScene, BadTrianglesAreRefusedWithAClearError) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<std::uint32_t> idx = {0, 1, 2};
  auto message = [&](const std::vector<glm::vec3>& p, const std::vector<std::uint32_t>& i) -> std::string {
    try {
      (void)EmbreeScene::from_triangles(p, i);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message({{0, 0, 0}, {1, 0, nan}, {0, 1, 0}}, idx).find("vertex 1"), std::string::npos);
  EXPECT_NE(message({{0, 0, 0}, {1, 0, 0}, {0, inf, 0}}, idx).find("vertex 2"), std::string::npos);
  EXPECT_NE(message({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {0, 1, 3}).find("out of range"), std::string::npos);
  EXPECT_NE(message({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {0, 1}).find("multiple of 3"), std::string::npos);
}

TEST(EmbreeScene, DegenerateAndExtremeTriangles) {
  // A degenerate triangle keeps its id slot but is never hit; triangles 1e7 away still work.
  const std::vector<glm::vec3> p = {{0, 0, 0},       {0, 0, 0},           {0, 0, 0},
                                    {1e7f, 1e7f, 0}, {1e7f + 8, 1e7f, 0}, {1e7f, 1e7f + 8, 0}};
  const std::vector<std::uint32_t> idx = {0, 1, 2, 3, 4, 5};
  const EmbreeScene scene = EmbreeScene::from_triangles(p, idx);
  Ray r;
  r.origin = {1e7f + 2, 1e7f + 2, 100};
  r.direction = {0, 0, -1};
  const OracleHit h = scene.intersect(r);
  ASSERT_TRUE(h.hit());
  EXPECT_EQ(h.triangle, 1u);
  EXPECT_NEAR(h.t, 100.0f, 1e-3f);
  r.origin = {0, 0, 1};
  EXPECT_FALSE(scene.intersect(r).hit());
}

TEST(EmbreeScene, MovedSceneKeepsWorking) {
  const std::vector<glm::vec3> p = {{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}};
  const std::vector<std::uint32_t> idx = {0, 1, 2};
  EmbreeScene a = EmbreeScene::from_triangles(p, idx);
  EmbreeScene b = std::move(a);
  Ray r;
  r.origin = {0, 0, 1};
  EXPECT_TRUE(b.intersect(r).hit());
  EXPECT_GE(b.build_ms(), 0.0);
  EXPECT_EQ(b.positions().size(), 3u);
  EXPECT_EQ(b.indices().size(), 3u);
}

}  // namespace
