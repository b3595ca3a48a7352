// `cullkit validate --animate`, `cullkit bench --animate` and `cullkit render --time` on the shared
// RecursiveSkeletons scene (skinned, animated): every frame checked against the oracle with zero
// false culls, the frame count and times reported, bad specs refused as usage errors.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <string>

#include "cli_util.hpp"
#include "test_data.hpp"

namespace cullkit::test {
namespace {

std::string skeletons() {
  const auto dir = shared_data_dir();
  if (!dir) return {};
  const auto f = *dir / "scenes" / "RecursiveSkeletons" / "RecursiveSkeletons.glb";
  return std::filesystem::exists(f) ? f.string() : std::string();
}

TEST(CliAnimate, ValidateChecksEveryFrameAgainstTheOracle) {
  const std::string scene = skeletons();
  if (scene.empty()) GTEST_SKIP() << "RecursiveSkeletons not found (shared data)";
  TempDir dir("cli-animate");
  const CliResult r =
      run_cli("validate '" + scene + "' --animate 0:2:5 --views 3 --size 48x32 --cull all --json", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["total"]["frames"], 5);
  EXPECT_EQ(j["total"]["views"], 15);
  EXPECT_EQ(j["total"]["false_culls"], 0);
  ASSERT_EQ(j["per_view"].size(), 15u);
  EXPECT_EQ(j["per_view"][0]["frame"], 0);
  EXPECT_DOUBLE_EQ(j["per_view"][14]["time"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(j["per_view"][3]["time"].get<double>(), 0.5);
  // The animation moves the objects: what the oracle sees or the culler keeps changes between
  // frames somewhere (the same views every frame).
  bool differs = false;
  for (std::size_t f = 1; f < 5; ++f) {
    for (std::size_t v = 0; v < 3; ++v) {
      const nlohmann::json& a = j["per_view"][v];
      const nlohmann::json& b = j["per_view"][3 * f + v];
      differs |= a["oracle_visible_nodes"] != b["oracle_visible_nodes"] || a["kept_nodes"] != b["kept_nodes"];
    }
  }
  EXPECT_TRUE(differs);
}

// A generated scene's motion (moving=F) drives --animate: the culler follows it through the
// object API (set_world + update, reported as culler_per_frame "update"), every frame checked
// against the oracle with zero false culls, for the structures with different update paths.
TEST(CliAnimate, GeneratedMotionFollowsThroughTheObjectApi) {
  TempDir dir("cli-animate-gen");
  const std::string spec = "gen:city:n=600,seed=3,moving=0.2";
  for (const char* structure : {"bvh", "octree", "kdtree", "flat"}) {
    SCOPED_TRACE(structure);
    const CliResult r =
        run_cli("validate " + spec + " --animate 0:3:6 --views 4 --size 48x32 --cull all --structure " +
                    structure + " --json",
                dir);
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["total"]["frames"], 6);
    EXPECT_EQ(j["total"]["false_culls"], 0);
    EXPECT_EQ(j["total"]["culler_per_frame"], "update");
    EXPECT_NEAR(j["total"]["generated_movers"].get<double>(), 120.0, 2.0);
    EXPECT_GT(j["total"]["oracle_visible"].get<std::uint64_t>(), 0u) << "vacuous: nothing seen";
    bool differs = false;
    for (std::size_t f = 1; f < 6; ++f) {
      for (std::size_t v = 0; v < 4; ++v) {
        differs |=
            j["per_view"][v]["oracle_visible_nodes"] != j["per_view"][4 * f + v]["oracle_visible_nodes"];
      }
    }
    EXPECT_TRUE(differs) << "the motion changes what the views see";
  }
  // A skinned scene changes mesh bounds, which the object API does not take: rebuilt per frame.
  const std::string scene = skeletons();
  if (scene.empty()) return;
  const CliResult r = run_cli("validate '" + scene + "' --animate 0:1:2 --views 2 --size 32x24 --json", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["total"]["culler_per_frame"], "rebuild");
}

// bench --animate on a generated moving scene: update_ms is the object-API hand-over, every frame
// validated.
TEST(CliAnimate, BenchPlaysGeneratedMotion) {
  TempDir dir("cli-animate-gen-bench");
  const CliResult b = run_cli(
      "bench gen:city:n=600,seed=3,moving=0.2 --animate 0:2:4 --structure bvh "
      "--size 64x48 --validate --no-raster --csv '" +
          dir.file("b.csv") + "'",
      dir);
  ASSERT_EQ(b.code, 0) << b.err;
  const std::vector<std::string> lines = split(slurp(dir.file("b.csv")), '\n');
  ASSERT_GE(lines.size(), 5u);  // header + 4 frames
  const std::vector<std::string> head = csv_fields(lines[0]);
  const auto col = [&](const char* name) {
    return static_cast<std::size_t>(std::find(head.begin(), head.end(), name) - head.begin());
  };
  ASSERT_LT(col("update_ms"), head.size());
  ASSERT_LT(col("false_culls"), head.size());
  for (std::size_t k = 2; k <= 4; ++k) {
    const std::vector<std::string> f = csv_fields(lines[k]);
    EXPECT_GE(std::stod(f[col("update_ms")]), 0.0) << "frame " << k - 1;
    EXPECT_EQ(f[col("false_culls")], "0") << "frame " << k - 1;
  }
}

TEST(CliAnimate, BenchAndRenderFollowTheAnimation) {
  const std::string scene = skeletons();
  if (scene.empty()) GTEST_SKIP() << "RecursiveSkeletons not found (shared data)";
  TempDir dir("cli-animate-bench");
  const CliResult b = run_cli("bench '" + scene +
                                  "' --animate 0:2:4 --structure bvh --size 64x48 --validate "
                                  "--no-raster --csv '" +
                                  dir.file("b.csv") + "'",
                              dir);
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_EQ(line_count(slurp(dir.file("b.csv"))), 5u);  // header + 4 frames
  const CliResult r0 = run_cli("render '" + scene + "' --size 64x48 --out '" + dir.file("a.png") +
                                   "' --stats '" + dir.file("a.json") + "' --time 0",
                               dir);
  ASSERT_EQ(r0.code, 0) << r0.err;
  const CliResult r1 = run_cli("render '" + scene + "' --size 64x48 --out '" + dir.file("b.png") +
                                   "' --stats '" + dir.file("b.json") + "' --time 1.5",
                               dir);
  ASSERT_EQ(r1.code, 0) << r1.err;
  EXPECT_EQ(nlohmann::json::parse(slurp(dir.file("b.json")))["time"], 1.5);
  EXPECT_NE(slurp(dir.file("a.png")), slurp(dir.file("b.png")));  // the pose differs
}

TEST(CliAnimate, BadSpecsAreUsageErrors) {
  TempDir dir("cli-animate-bad");
  for (const char* spec : {"0:1", "1:0:5", "0:1:0", "a:1:3", "0:1:3:4", "0:nan:2"}) {
    const CliResult r = run_cli(std::string("validate gen:city:n=10 --animate '") + spec + "'", dir);
    EXPECT_EQ(r.code, 2) << spec << ": " << r.err;
    EXPECT_NE(r.err.find("--animate"), std::string::npos) << r.err;
  }
  const CliResult f = run_cli("bench gen:city:n=10 --animate 0:1:3 --frames 5", dir);
  EXPECT_EQ(f.code, 2) << f.err;
  const CliResult t = run_cli("render gen:city:n=10 --out x.png --time inf", dir);
  EXPECT_EQ(t.code, 2) << t.err;
}

}  // namespace
}  // namespace cullkit::test
