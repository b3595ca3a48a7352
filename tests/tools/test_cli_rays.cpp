// `cullkit rays`: JSON fields, zero mismatches against Embree on a generated scene for every
// structure, seeded reproducibility, usage and bad-input exit codes.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli_util.hpp"

namespace {

using cullkit::test::run_cli;
using cullkit::test::TempDir;

TEST(CliRays, EveryStructureAgreesWithEmbreeOnAGeneratedCity) {
  TempDir dir("cli-rays");
  for (const char* structure : {"bvh", "kdtree", "bsp"}) {
    const auto r = run_cli(
        std::string("rays gen:city:n=200 --structure ") + structure + " --count 3000 --seed 4 --json", dir);
    ASSERT_EQ(r.code, 0) << structure << ": " << r.err;
    const auto j = nlohmann::json::parse(r.out);
    for (const char* key :
         {"rays", "mismatches", "build_ms", "embree_build_ms", "mrays_per_s", "embree_mrays_per_s"}) {
      EXPECT_TRUE(j.contains(key)) << key;
    }
    EXPECT_EQ(j["rays"].get<int>(), 3000);
    EXPECT_EQ(j["mismatches"].get<int>(), 0);
    EXPECT_GT(j["hits"].get<int>(), 500);
    EXPECT_GT(j["mrays_per_s"].get<double>(), 0.0);
    EXPECT_GT(j["embree_mrays_per_s"].get<double>(), 0.0);
    EXPECT_GE(j["build_ms"].get<double>(), 0.0);
  }
}

// The batch (closest_triangle_hits) against single rays: identical in every --batch mode, and
// the report names how it ran; Embree's stream rate is reported beside rtcIntersect1's.
TEST(CliRays, BatchModesAgreeWithSingleRays) {
  TempDir dir("cli-rays-batch");
  for (const char* structure : {"bvh", "kdtree"}) {
    for (const char* mode : {"auto", "sequential", "interleaved"}) {
      const auto r = run_cli(std::string("rays gen:city:n=200 --structure ") + structure +
                                 " --count 2000 --seed 5 --batch " + mode + " --json",
                             dir);
      ASSERT_EQ(r.code, 0) << structure << " " << mode << ": " << r.err;
      const auto j = nlohmann::json::parse(r.out);
      EXPECT_EQ(j["batch_differences"].get<int>(), 0) << structure << " " << mode;
      EXPECT_EQ(j["mismatches"].get<int>(), 0) << structure << " " << mode;
      // A 200-building city's layout is far below the automatic threshold.
      EXPECT_EQ(j["batch"].get<std::string>(),
                std::string(mode) == "interleaved" ? "interleaved" : "sequential");
      EXPECT_GT(j["single_ray_mrays_per_s"].get<double>(), 0.0);
      EXPECT_GT(j["embree_stream_mrays_per_s"].get<double>(), 0.0);
    }
  }
  EXPECT_EQ(run_cli("rays gen:city:n=10 --batch sideways", dir).code, 2);
}

TEST(CliRays, SameSeedSameHitsAndThreadsOption) {
  TempDir dir("cli-rays-seed");
  const auto a =
      run_cli("rays gen:scatter:n=100 --structure kdtree --count 1000 --seed 9 --threads 1 --json", dir);
  const auto b =
      run_cli("rays gen:scatter:n=100 --structure kdtree --count 1000 --seed 9 --threads 2 --json", dir);
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_EQ(nlohmann::json::parse(a.out)["hits"], nlohmann::json::parse(b.out)["hits"]);
}

TEST(CliRays, UsageAndBadInput) {
  TempDir dir("cli-rays-bad");
  EXPECT_EQ(run_cli("rays gen:city:n=10 --structure octree", dir).code, 2);
  EXPECT_EQ(run_cli("rays gen:city:n=10 --count 0", dir).code, 2);
  EXPECT_EQ(run_cli("rays", dir).code, 2);
  const auto missing = run_cli("rays /nonexistent/scene.gltf", dir);
  EXPECT_EQ(missing.code, 1);
  EXPECT_FALSE(missing.err.empty());
  const auto text = run_cli("rays gen:city:n=50 --count 500", dir);
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("mismatches"), std::string::npos);
}

}  // namespace
