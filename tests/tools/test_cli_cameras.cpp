// Scene cameras (`--camera gltf:N`, `--camera NAME`) in render, validate, bench and demo, named
// errors for cameras a file does not have, and the bird's-eye view at any scene size.
#include "cli_util.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <glm/glm.hpp>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace {

using cullkit::test::decode_png;
using cullkit::test::one_line_error;
using cullkit::test::run_cli;
using cullkit::test::slurp;
using cullkit::test::TempDir;

// Runs `cullkit gen SPEC --out FILE.gltf` and returns the parsed JSON document.
nlohmann::json generate(const std::string& spec, const std::string& file, const TempDir& dir) {
  const auto r = run_cli("gen " + spec + " --out '" + file + "'", dir);
  EXPECT_EQ(r.code, 0) << r.err;
  return nlohmann::json::parse(slurp(file));
}

void save(const nlohmann::json& j, const std::string& file) {
  std::ofstream(file) << j.dump();
}

// A generated city with two cameras. glTF camera 1 ("cam_top", looking straight down) sits on
// the first root so the loader meets it before camera 0 ("cam_front", at the city's +z edge
// looking along -z): gltf:N must follow the file's camera index, not the order met.
struct CameraScene {
  std::string file;
  glm::vec3 front_eye{0.0f};
  glm::vec3 top_eye{0.0f};
};

CameraScene camera_scene(const TempDir& dir) {
  CameraScene s;
  s.file = dir.file("cams.gltf");
  nlohmann::json j = generate("city:n=400,seed=3", s.file, dir);
  const auto info = run_cli("info '" + s.file + "' --json", dir);
  const auto b = nlohmann::json::parse(info.out)["bounds"];
  const float cx = 0.5f * (b["min"][0].get<float>() + b["max"][0].get<float>());
  const float cz = 0.5f * (b["min"][2].get<float>() + b["max"][2].get<float>());
  const float top = b["max"][1].get<float>();
  s.front_eye = glm::vec3(cx, 0.5f * top, b["max"][2].get<float>());
  s.top_eye = glm::vec3(cx, top + 100.0f, cz);
  j["cameras"] = nlohmann::json::array(
      {{{"type", "perspective"},
        {"name", "cam_front"},
        {"perspective", {{"yfov", 0.8}, {"znear", 0.5}, {"zfar", 5000.0}}}},
       {{"type", "perspective"}, {"name", "cam_top"}, {"perspective", {{"yfov", 1.2}, {"znear", 1.0}}}}});
  auto& nodes = j["nodes"];
  nodes.push_back({{"name", "front_node"},
                   {"camera", 0},
                   {"translation", {s.front_eye.x, s.front_eye.y, s.front_eye.z}}});
  nodes.push_back({{"name", "top_node"},
                   {"camera", 1},
                   {"translation", {s.top_eye.x, s.top_eye.y, s.top_eye.z}},
                   {"rotation", {-0.70710678, 0.0, 0.0, 0.70710678}}});
  auto& roots = j["scenes"][0]["nodes"];
  roots.insert(roots.begin(), static_cast<int>(nodes.size() - 1));  // top_node first
  roots.push_back(static_cast<int>(nodes.size() - 2));
  save(j, s.file);
  return s;
}

glm::vec3 vec(const nlohmann::json& a) {
  return {a[0].get<float>(), a[1].get<float>(), a[2].get<float>()};
}

TEST(CliCameras, RenderUsesTheFilesCameras) {
  TempDir dir("cameras");
  const CameraScene s = camera_scene(dir);
  const std::string stats = dir.file("s.json");
  for (const std::string& which : {std::string("gltf:0"), std::string("cam_front")}) {
    const auto r =
        run_cli("render '" + s.file + "' --camera " + which + " --size 320x200 --samples 1 --out '" +
                    dir.file("f.png") + "' --stats '" + stats + "'",
                dir);
    ASSERT_EQ(r.code, 0) << which << ": " << r.err;
    const auto j = nlohmann::json::parse(slurp(stats));
    EXPECT_LT(glm::length(vec(j["camera"]["eye"]) - s.front_eye), 1e-3f) << which;
    const glm::vec3 forward = vec(j["camera"]["target"]) - vec(j["camera"]["eye"]);
    EXPECT_LT(glm::length(forward - glm::vec3(0, 0, -1)), 1e-4f) << which;
    EXPECT_NEAR(j["camera"]["fovy_deg"].get<double>(), 0.8 * 180.0 / 3.14159265358979, 1e-3);
    EXPECT_NEAR(j["camera"]["near"].get<double>(), 0.5, 1e-6);
    EXPECT_EQ(j["camera"]["source"], "gltf:0 cam_front");
    EXPECT_GT(j["stages"]["frustum"]["objects_culled"].get<int>(), 0) << "looking one way from the edge";
  }
  const auto r = run_cli("render '" + s.file + "' --camera gltf:1 --size 320x200 --samples 1 --out '" +
                             dir.file("t.png") + "' --stats '" + stats + "'",
                         dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(slurp(stats));
  EXPECT_LT(glm::length(vec(j["camera"]["eye"]) - s.top_eye), 1e-3f);
  EXPECT_LT(glm::length(vec(j["camera"]["target"]) - vec(j["camera"]["eye"]) - glm::vec3(0, -1, 0)), 1e-4f);
  EXPECT_EQ(j["camera"]["far"], nullptr) << "no zfar: infinite far plane";
  EXPECT_EQ(j["camera"]["source"], "gltf:1 cam_top");
}

TEST(CliCameras, MissingCamerasAreNamed) {
  TempDir dir("cameras");
  const CameraScene s = camera_scene(dir);
  const std::string out = " --out '" + dir.file("x.png") + "'";
  for (const std::string& cmd : {"render '" + s.file + "' --size 64x48" + out, "validate '" + s.file + "'",
                                 "bench '" + s.file + "' --frames 1", "demo --scene '" + s.file + "'"}) {
    for (const auto& [camera, named] :
         {std::pair<std::string, std::string>{"gltf:2", "no camera gltf:2"},
          std::pair<std::string, std::string>{"cam_side", "no camera 'cam_side'"}}) {
      const auto r = run_cli(cmd + " --camera " + camera, dir);
      EXPECT_EQ(r.code, 2) << cmd << " " << camera << ": " << r.err;
      EXPECT_TRUE(one_line_error(r.err)) << r.err;
      EXPECT_NE(r.err.find(named), std::string::npos) << r.err;
      EXPECT_NE(r.err.find("gltf:0 'cam_front'"), std::string::npos) << "lists the file's cameras: " << r.err;
    }
  }
  const auto r = run_cli("render gen:city:n=20 --camera gltf:0" + out, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("no camera gltf:0 (its cameras: none"), std::string::npos) << r.err;
}

TEST(CliCameras, ValidateBenchAndDemoUseTheCamera) {
  TempDir dir("cameras");
  const CameraScene s = camera_scene(dir);
  auto r = run_cli("validate '" + s.file + "' --camera cam_front --size 96x64 --cull all --json", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["per_view"].size(), 1u);
  EXPECT_LT(glm::length(vec(j["per_view"][0]["camera"]["eye"]) - s.front_eye), 1e-3f);
  EXPECT_EQ(j["total"]["false_culls"].get<int>(), 0);
  r = run_cli("validate '" + s.file + "' --camera cam_front --views 3", dir);
  EXPECT_EQ(r.code, 2) << "--views contradicts --camera";
  // bench holds the camera: every frame culls the same objects.
  const std::string csv = dir.file("b.csv");
  r = run_cli("bench '" + s.file +
                  "' --camera gltf:0 --frames 3 --structure bvh --cull frustum --no-raster --csv '" + csv +
                  "'",
              dir);
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream lines(slurp(csv));
  std::string line;
  std::getline(lines, line);
  std::set<std::string> kept;
  while (std::getline(lines, line)) {
    std::vector<std::string> f;
    std::string cell;
    std::istringstream in(line);
    while (std::getline(in, cell, ',')) f.push_back(cell);
    kept.insert(f.at(11) + "/" + f.at(14));
  }
  EXPECT_EQ(kept.size(), 1u) << "a held camera gives the same result every frame";
  EXPECT_EQ(run_cli("bench '" + s.file + "' --camera gltf:0 --path x.json --frames 1", dir).code, 2);
  r = run_cli("demo --scene '" + s.file + "' --camera cam_top --size 160x100", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  char eye[96];
  std::snprintf(eye, sizeof eye, "camera eye (%.1f, %.1f, ", s.top_eye.x, s.top_eye.y);  // z may print -0.0
  EXPECT_NE(r.out.find(eye), std::string::npos) << r.out;
}

// The default bird's-eye view of a city scaled to about 9e6 m across looks like the unscaled one
// (it used to fail: its look-at target, 1 m below the eye, collapsed onto the eye in float).
TEST(CliCameras, BirdsEyeViewAtAnyScale) {
  TempDir dir("cameras");
  const std::string small = dir.file("small.gltf");
  const std::string big = dir.file("big.gltf");
  (void)generate("city:n=200,seed=1", small, dir);
  nlohmann::json j = generate("city:n=200,seed=1", big, dir);
  j["nodes"].push_back(
      {{"name", "world_scale"}, {"scale", {3e4, 3e4, 3e4}}, {"children", j["scenes"][0]["nodes"]}});
  j["scenes"][0]["nodes"] = {static_cast<int>(j["nodes"].size() - 1)};
  save(j, big);
  const auto info = nlohmann::json::parse(run_cli("info '" + big + "' --json", dir).out);
  ASSERT_GT(info["bounds"]["max"][0].get<double>() - info["bounds"]["min"][0].get<double>(), 4e6);
  std::vector<cullkit::test::Image> images;
  for (const std::string& file : {small, big}) {
    const std::string png = dir.file("top.png");
    const auto r = run_cli(
        "render '" + file + "' --view top --overlay none --size 400x300 --samples 1 --out '" + png + "'",
        dir);
    ASSERT_EQ(r.code, 0) << file << ": " << r.err;
    images.push_back(decode_png(png));
  }
  EXPECT_GT(images[1].distinct_colors(), 8u);
  EXPECT_LT(differing_pixels(images[0], images[1]), 400u * 180u / 100u) << "scaled scene, same picture (1%)";
  // Both views together at that scale, with the frustum drawn.
  const auto r =
      run_cli("render '" + big + "' --size 400x300 --samples 1 --out '" + dir.file("both.png") + "'", dir);
  EXPECT_EQ(r.code, 0) << r.err;
}

}  // namespace
