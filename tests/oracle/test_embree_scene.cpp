// EmbreeScene: known hits on hand-made geometry, packets equal single rays, bad input refused;
// the agreement rule (compare_hits) on recorded and constructed disagreements.
#include <cullkit/oracle/embree_scene.hpp>
#include <cullkit/oracle/ray_check.hpp>
#include <cullkit/spatial/triangle_intersector.hpp>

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

TEST(EmbreeScene, PacketsAndStreamsEqualSingleRays) {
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
  rays[700].direction = glm::vec3(0.0f);                       // untraceable in the stream
  std::vector<OracleHit> h8(rays.size()), h16(rays.size()), hm(rays.size());
  scene.intersect8(rays, h8);
  scene.intersect16(rays, h16);
  scene.intersect_stream(rays, hm);  // rtcIntersect1M: several chunks of 256
  std::size_t hits = 0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const OracleHit h1 = scene.intersect(rays[i]);
    hits += h1.hit() ? 1 : 0;
    ASSERT_EQ(h1.triangle, h8[i].triangle) << i;
    ASSERT_EQ(h1.triangle, h16[i].triangle) << i;
    ASSERT_EQ(h1.triangle, hm[i].triangle) << i;
    if (h1.hit()) {
      EXPECT_FLOAT_EQ(h1.t, h8[i].t);
      EXPECT_FLOAT_EQ(h1.t, h16[i].t);
      EXPECT_EQ(h1.t, hm[i].t);
    }
  }
  EXPECT_FALSE(h8[5].hit());
  EXPECT_FALSE(hm[5].hit());
  EXPECT_FALSE(hm[700].hit());
  EXPECT_GT(hits, rays.size() / 10) << "the test must exercise hits";
  std::vector<OracleHit> wrong(3);
  EXPECT_THROW(scene.intersect8(rays, wrong), std::invalid_argument);
  EXPECT_THROW(scene.intersect_stream(rays, wrong), std::invalid_argument);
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

// ---- the agreement rule of ray_check.hpp on recorded disagreements --------------------------

// Ray 14994 of `cullkit rays MetalRoughSpheresNoTextures --seed 1` (coordinates round-trip as
// printed with 9 digits) and the two triangles it grazes (ids 543837 and 543884 of that scene):
// the ray is aimed at a shared vertex and runs within 0.1 degrees of the faces' plane.
struct RecordedGraze {
  Ray ray{{0.00389907742f, -0.00125064165f, -0.00690779183f},
          {-0.00199528877f, 0.00091620005f, 0.00394480722f}};
  std::vector<glm::vec3> positions{{0.00190277107f, -0.000334152312f, -0.00296273408f},
                                   {0.00192090985f, -0.000339829625f, -0.00297242193f},
                                   {0.00192273827f, -0.000339829625f, -0.00296765147f},
                                   {0.00190522382f, -0.000334152312f, -0.00295687583f}};
  std::vector<std::uint32_t> indices{0, 1, 2, 3, 0, 2};
};

TEST(RayAgreement, RecordedEmbreeMissIsAnEdgeTieBothAnswersLegitimate) {
  const RecordedGraze g;
  const cullkit::TriangleMeshView mesh{g.positions, g.indices};
  cullkit::TriangleIntersector ours{mesh};
  const float t0 = ours(0, g.ray);
  ASSERT_LT(t0, 1.0f);  // Our watertight test hits the nearer triangle just before the vertex.
  const EmbreeScene oracle = EmbreeScene::from_triangles(g.positions, g.indices);
  const OracleHit embree = oracle.intersect(g.ray);
  // In double (exact differences) the ray does pass inside triangle 0, 2e-11 from an edge...
  const auto c = cullkit::ray_triangle_clearance(g.ray, g.positions[0], g.positions[1], g.positions[2]);
  const double u = cullkit::boundary_uncertainty(g.ray, g.positions[0], g.positions[1], g.positions[2]);
  EXPECT_GT(c.signed_distance, 0.0);
  EXPECT_LT(c.signed_distance, u);
  // ...but one ulp of the float origin moves the ray to the other side of that edge: the input
  // cannot decide it, so hitting and missing are both legitimate answers for this ray.
  bool flips = false;
  for (int axis = 0; axis < 3; ++axis) {
    for (float toward : {-1.0f, 1.0f}) {
      Ray moved = g.ray;
      moved.origin[axis] = std::nextafter(moved.origin[axis], toward);
      const auto m = cullkit::ray_triangle_clearance(moved, g.positions[0], g.positions[1], g.positions[2]);
      flips = flips || m.signed_distance < 0.0;
    }
  }
  EXPECT_TRUE(flips);
  // Whatever Embree answers (on the recorded scene it missed both faces), the rule accepts it.
  EXPECT_NE(cullkit::compare_hits(g.ray, embree, 0, t0, g.positions, g.indices),
            cullkit::HitAgreement::mismatch);
  EXPECT_EQ(cullkit::compare_hits(g.ray, OracleHit{}, 0, t0, g.positions, g.indices),
            cullkit::HitAgreement::edge_tie);
}

TEST(RayAgreement, SkippedInteriorHitsAndPhantomHitsAreMismatches) {
  // Two parallel unit triangles at z = -2 and z = -4; a ray down -z through their interiors.
  const std::vector<glm::vec3> p{{-1, -1, -2}, {1, -1, -2}, {0, 1, -2},
                                 {-1, -1, -4}, {1, -1, -4}, {0, 1, -4}};
  const std::vector<std::uint32_t> idx{0, 1, 2, 3, 4, 5};
  const Ray ray{{0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, -1.0f}};
  OracleHit near_hit;
  near_hit.triangle = 0;
  near_hit.t = 2.0f;
  OracleHit far_hit;
  far_hit.triangle = 1;
  far_hit.t = 4.0f;
  using cullkit::HitAgreement;
  EXPECT_EQ(cullkit::compare_hits(ray, near_hit, 0, 2.0f, p, idx), HitAgreement::same);
  EXPECT_EQ(cullkit::compare_hits(ray, near_hit, 0, 2.00001f, p, idx), HitAgreement::same);
  // We skip the near interior hit (a traversal bug) or miss everything.
  EXPECT_EQ(cullkit::compare_hits(ray, near_hit, 1, 4.0f, p, idx), HitAgreement::mismatch);
  EXPECT_EQ(cullkit::compare_hits(ray, near_hit, OracleHit::none, 0.0f, p, idx), HitAgreement::mismatch);
  // Embree skips it (its answer would be wrong, and is reported).
  EXPECT_EQ(cullkit::compare_hits(ray, far_hit, 0, 2.0f, p, idx), HitAgreement::mismatch);
  // A phantom hit: a triangle the ray passes far outside of.
  const Ray beside{{5.0f, 0.0f, 0.0f}, {0.0f, 0.0f, -1.0f}};
  EXPECT_EQ(cullkit::compare_hits(beside, OracleHit{}, 0, 2.0f, p, idx), HitAgreement::mismatch);
  // Same triangle at a wrong distance on a well-conditioned ray.
  EXPECT_EQ(cullkit::compare_hits(ray, near_hit, 0, 2.1f, p, idx), HitAgreement::mismatch);
  // A ray exactly through the shared-edge region of the boundary: a miss is an edge tie.
  const Ray on_edge{{0.0f, -1.0f, 0.0f}, {0.0f, 0.0f, -1.0f}};
  EXPECT_EQ(cullkit::compare_hits(on_edge, OracleHit{}, 0, 2.0f, p, idx), HitAgreement::edge_tie);
}

TEST(RayAgreement, PreciseIntersectorKeepsDistanceOnFarSlivers) {
  // A 7-unit sliver 20 units from the origin (Sauerbraten_zdm2 has such faces): t comes from the
  // plane equation, so it matches the double-precision plane crossing to float precision.
  const glm::vec3 a(-13.3f, 20.0f, -17.1f), b(-6.2f, 20.05f, -17.12f), c(-13.25f, 20.03f, -17.08f);
  const glm::vec3 origin(-19.4866f, 20.0765f, -19.7069f);
  const Ray ray{origin, (a + b + c) / 3.0f - origin};
  cullkit::TriangleHit hit{};
  ASSERT_TRUE(cullkit::intersect_triangle_precise(ray, a, b, c, hit));
  {
    const glm::dvec3 n = glm::cross(glm::dvec3(b) - glm::dvec3(a), glm::dvec3(c) - glm::dvec3(a));
    const double exact =
        glm::dot(n, glm::dvec3(a) - glm::dvec3(ray.origin)) / glm::dot(n, glm::dvec3(ray.direction));
    EXPECT_NEAR(hit.t, exact, 4e-7 * exact);
  }
}

}  // namespace
