// The oracle's traceable range (oracle_range.hpp, docs/oracle.md): a cube scaled past it is
// refused when the Embree scene is built (never an abort inside Embree, never a vacuous pass),
// rays outside it miss without reaching Embree and are refused by the checks, and a cube at the
// limit traces correctly.
#include <cullkit/culling/culler.hpp>
#include <cullkit/oracle/embree_scene.hpp>
#include <cullkit/oracle/oracle_range.hpp>
#include <cullkit/oracle/raster_check.hpp>
#include <cullkit/oracle/ray_check.hpp>
#include <cullkit/oracle/visibility_oracle.hpp>
#include <cullkit/scene/mesh_generators.hpp>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using cullkit::EmbreeScene;
using cullkit::Ray;

/// One unit cube ([-1, 1]^3) on a node scaled by `scale`.
cullkit::Scene scaled_cube(float scale) {
  cullkit::Scene s;
  cullkit::Mesh m;
  m.primitives.push_back(cullkit::make_box(glm::vec3(1.0f)));
  (void)s.add_mesh(std::move(m));
  (void)s.graph.add_node(
      cullkit::invalid_node, "cube",
      cullkit::LocalTransform::from_trs(glm::vec3(0.0f), glm::quat(1, 0, 0, 0), glm::vec3(scale)), 0);
  s.graph.update_all();
  return s;
}

TEST(OracleRange, ScenesBeyondTheRangeAreRefusedWhenBuilt) {
  // 5e17..1.5e18 aborted inside Embree's ray.valid(); past 1e19 every ray was NaN; from 1e13
  // Embree missed hits. All are refused with a message naming the node and the range.
  for (const float scale : {2e12f, 1e13f, 5e17f, 1.5e18f, 1e19f, 1e30f}) {
    try {
      (void)EmbreeScene::from_scene(scaled_cube(scale));
      ADD_FAILURE() << "scale " << scale << " was accepted";
    } catch (const std::out_of_range& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("node 0"), std::string::npos) << what;
      EXPECT_NE(what.find("outside the range the Embree oracle traces"), std::string::npos) << what;
    }
  }
  const std::vector<glm::vec3> far = {{0, 0, 0}, {2e12f, 0, 0}, {0, 1, 0}};
  const std::vector<std::uint32_t> idx = {0, 1, 2};
  EXPECT_THROW((void)EmbreeScene::from_triangles(far, idx), std::out_of_range);
}

TEST(OracleRange, TheLimitItselfTracesAndAgrees) {
  const cullkit::Scene scene = scaled_cube(cullkit::kOracleMaxCoordinate);
  const EmbreeScene oracle = EmbreeScene::from_scene(scene);
  ASSERT_EQ(oracle.triangle_count(), 12u);
  // The ray mix around the cube is in range, and every ray aimed into the box from outside hits.
  const std::vector<Ray> rays = cullkit::make_ray_mix(oracle.positions(), oracle.indices(), 400, 7);
  EXPECT_NO_THROW(cullkit::require_oracle_rays(rays, "test"));
  std::size_t aimed = 0, hits = 0;
  for (std::size_t i = 1; i < rays.size(); i += 4) {  // kind 1: outside, aimed at a box point
    ++aimed;
    hits += oracle.intersect(rays[i]).hit() ? 1 : 0;
  }
  EXPECT_EQ(hits, aimed);
  Ray r;
  r.origin = {0.0f, 0.0f, 5e12f};
  r.direction = {0.0f, 0.0f, -1.0f};
  const cullkit::OracleHit h = oracle.intersect(r);
  ASSERT_TRUE(h.hit());
  EXPECT_NEAR(h.t, 4e12f, 4e12f * 1e-6f);
  // The raster comparison traces the same scene without refusing it.
  const auto c = cullkit::compare_with_embree(scene, oracle, 2, 32, 24);
  EXPECT_EQ(c.pixels, 2u * 32u * 24u);
  EXPECT_GT(c.covered, 0u);
}

TEST(OracleRange, RaysOutsideTheRangeMissWithoutEmbreeAndAreRefusedByChecks) {
  const EmbreeScene oracle = EmbreeScene::from_scene(scaled_cube(1.0f));
  Ray inside;
  inside.origin = {0.0f, 0.0f, 5.0f};
  inside.direction = {0.0f, 0.0f, -1.0f};
  ASSERT_TRUE(oracle.intersect(inside).hit());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<Ray> bad(4, inside);
  bad[0].origin.z = 2e13f;      // past kOracleMaxRayOrigin
  bad[1].direction.z = -1e19f;  // past Embree's FLT_LARGE: used to abort in ray.valid()
  bad[2].origin.x = nan;
  bad[3].direction = glm::vec3(0.0f);
  std::vector<cullkit::OracleHit> hits(bad.size());
  for (const Ray& r : bad) {
    EXPECT_FALSE(cullkit::oracle_ray_in_range(r));
    EXPECT_FALSE(oracle.intersect(r).hit());
    EXPECT_FALSE(oracle.occluded(r));
  }
  oracle.intersect8(bad, hits);
  oracle.intersect16(bad, hits);
  oracle.intersect_stream(bad, hits);
  for (const auto& h : hits) EXPECT_FALSE(h.hit());
  try {
    cullkit::require_oracle_rays(bad, "check");
    ADD_FAILURE() << "out-of-range rays accepted";
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("check: ray 0 origin (0, 0, 2e+13)"), std::string::npos) << e.what();
  }
}

TEST(OracleRange, TheVisibilityOracleRefusesScenesAndViewsBeyondIt) {
  const cullkit::Scene far = scaled_cube(1e18f);
  const cullkit::Culler far_culler = cullkit::Culler::build(far, cullkit::CullerConfig{});
  EXPECT_THROW(cullkit::VisibilityOracle(far, far_culler), std::out_of_range);

  const cullkit::Scene near = scaled_cube(1.0f);
  const cullkit::Culler culler = cullkit::Culler::build(near, cullkit::CullerConfig{});
  const cullkit::VisibilityOracle oracle(near, culler);
  const glm::vec3 eye(0.0f, 0.0f, 5.0f);
  const glm::mat4 proj = glm::perspective(1.0f, 1.0f, 0.1f, 100.0f);
  cullkit::VisibilityImage image;
  ASSERT_TRUE(oracle.render(
      cullkit::make_view(glm::lookAt(eye, glm::vec3(0.0f), glm::vec3(0, 1, 0)), proj, 8, 8), image));
  EXPECT_NE(image.object[4 * 8 + 4], cullkit::VisibilityImage::none);
  // An eye past the ray-origin limit: refused (false), not an empty image that would pass.
  const glm::vec3 far_eye(0.0f, 0.0f, 5e13f);
  const glm::mat4 far_proj = glm::perspective(1.0f, 1.0f, 1e9f, 1e14f);
  EXPECT_FALSE(oracle.render(
      cullkit::make_view(glm::lookAt(far_eye, glm::vec3(0.0f), glm::vec3(0, 1, 0)), far_proj, 8, 8), image));
}

}  // namespace
