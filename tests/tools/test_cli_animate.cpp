// `cullkit validate --animate`, `cullkit bench --animate` and `cullkit render --time` on the shared
// RecursiveSkeletons scene (skinned, animated): every frame checked against the oracle with zero
// false culls, the frame count and times reported, bad specs refused as usage errors.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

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
