// `cullkit path`: default camera paths (orbit outside, walk through rooms) in the JSON format.
#include "cli_util.hpp"

#include <cullkit/raster/camera_path.hpp>
#include <cullkit/scene/scene_generators.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <set>

namespace {

using cullkit::test::one_line_error;
using cullkit::test::run_cli;
using cullkit::test::slurp;
using cullkit::test::TempDir;

cullkit::CameraPathDesc desc_from(const nlohmann::json& j) {
  cullkit::CameraPathDesc d;
  for (const auto& w : j.at("waypoints"))
    d.waypoints.emplace_back(w[0].get<float>(), w[1].get<float>(), w[2].get<float>());
  d.spline.closed = j.at("closed").get<bool>();
  d.spline.kind =
      j.at("spline") == "c2_aframe" ? cullkit::SplineKind::c2_aframe : cullkit::SplineKind::c1_catmull_rom;
  d.look = j.at("look") == "target" ? cullkit::LookMode::target : cullkit::LookMode::tangent;
  if (d.look == cullkit::LookMode::target) {
    d.look_target =
        glm::vec3(j["target"][0].get<float>(), j["target"][1].get<float>(), j["target"][2].get<float>());
  }
  d.fovy_degrees = j.at("fovy_deg").get<float>();
  return d;
}

TEST(CliPath, CityOrbitStaysOutsideTheScene) {
  TempDir dir("path");
  const std::string out = dir.file("orbit.json");
  const auto r = run_cli("path gen:city:n=400,seed=3 --out '" + out + "'", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(slurp(out));
  EXPECT_EQ(j.at("format"), "cullkit-camera-path");
  EXPECT_EQ(j.at("version"), 1);
  EXPECT_EQ(j.at("look"), "target");
  EXPECT_TRUE(j.at("closed").get<bool>());
  const cullkit::CameraPath path(desc_from(j));
  EXPECT_NEAR(path.length(), j.at("length").get<float>(), 1e-3f * path.length());
  const cullkit::Scene scene = cullkit::generate_scene("city:n=400,seed=3");
  const cullkit::Aabb b = cullkit::compute_stats(scene).bounds;
  for (int k = 0; k < 100; ++k) {
    const auto pose = path.pose_at_fraction(k / 100.0f);
    EXPECT_FALSE(cullkit::contains(b, pose.eye)) << "frame " << k << " is inside the scene bounds";
    EXPECT_LT(glm::length(pose.target - b.center()), 1e-3f * glm::length(b.size()));
  }
}

TEST(CliPath, RoomsWalkGoesThroughDoorways) {
  TempDir dir("path");
  const std::string out = dir.file("walk.json");
  const auto r = run_cli("path gen:rooms:n=600,seed=5 --out '" + out + "'", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(slurp(out));
  EXPECT_EQ(j.at("look"), "tangent");
  EXPECT_FALSE(j.at("closed").get<bool>());
  const cullkit::CameraPath path(desc_from(j));
  const cullkit::Scene scene = cullkit::generate_scene("rooms:n=600,seed=5");
  ASSERT_GE(scene.cells.size(), 2u);
  // Every sampled eye lies inside some cell (the walk never leaves the building), and the walk
  // visits at least two cells.
  std::set<std::size_t> visited;
  for (int k = 0; k <= 200; ++k) {
    const auto pose = path.pose_at_fraction(k / 200.0f);
    bool inside = false;
    for (std::size_t c = 0; c < scene.cells.size(); ++c) {
      if (cullkit::contains(scene.cells[c].bounds, pose.eye)) {
        inside = true;
        visited.insert(c);
      }
    }
    EXPECT_TRUE(inside) << "frame " << k << " at " << pose.eye.x << "," << pose.eye.y << "," << pose.eye.z;
  }
  EXPECT_GE(visited.size(), 2u);
  // Forced kinds.
  EXPECT_EQ(run_cli("path gen:rooms:n=600,seed=5 --kind orbit --out '" + out + "'", dir).code, 0);
  EXPECT_EQ(nlohmann::json::parse(slurp(out)).at("look"), "target");
}

TEST(CliPath, BadInputAndUsage) {
  TempDir dir("path");
  auto r = run_cli("path '" + dir.file("none.glb") + "' --out '" + dir.file("p.json") + "'", dir);
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(one_line_error(r.err)) << r.err;
  r = run_cli("path gen:city:n=50 --kind walk --out '" + dir.file("p.json") + "'", dir);
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(one_line_error(r.err)) << r.err;
  r = run_cli("path gen:city:n=50 --kind spiral --out '" + dir.file("p.json") + "'", dir);
  EXPECT_EQ(r.code, 2);
  r = run_cli("path gen:city:n=50", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(one_line_error(r.err)) << r.err;
}

}  // namespace
