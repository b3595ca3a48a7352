// `cullkit info` as a user runs it: JSON fields and counts on shared scenes, a generated scene,
// a malformed file (one "error: FILE: PATH: reason" line, exit 1) and usage errors (exit 2).
#include "test_data.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

namespace {

struct RunResult {
  int exit_code{-1};
  std::string out;
  std::string err;
};

/// Runs the built cullkit with `args` (already shell-quoted), capturing stdout and stderr.
RunResult run_cli(const std::string& args) {
  const std::string err_file = std::string(CULLKIT_BINARY_DIR) + "/test_cli_info_stderr.txt";
  const std::string cmd = std::string("'") + CULLKIT_CLI_PATH + "' " + args + " 2>'" + err_file + "'";
  RunResult r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.out.append(buf.data(), n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err_file);
  std::stringstream ss;
  ss << in.rdbuf();
  r.err = ss.str();
  return r;
}

std::string quote(const std::string& s) {
  return "'" + s + "'";
}

void expect_info_fields(const nlohmann::json& j) {
  const std::set<std::string> expected = {"nodes",         "mesh_nodes",     "meshes",          "primitives",
                                          "vertices",      "mesh_triangles", "scene_triangles", "bounds",
                                          "closed_meshes", "warnings"};
  std::set<std::string> got;
  for (const auto& [k, v] : j.items()) got.insert(k);
  EXPECT_EQ(got, expected);
  EXPECT_TRUE(j["warnings"].is_array());
}

TEST(CliInfo, SharedScenesMatchTheManifest) {
  CULLKIT_REQUIRE_SHARED_DATA(shared);
  std::ifstream in(shared / "scenes" / "manifest.json");
  const nlohmann::json manifest = nlohmann::json::parse(in);
  int checked = 0;
  for (const auto& e : manifest) {
    const std::string name = e["name"].get<std::string>();
    if (name != "OrientationTest" && name != "NegativeScaleTest" && name != "RecursiveSkeletons") continue;
    const auto file = shared / "scenes" / name / e["main"].get<std::string>();
    const RunResult r = run_cli("info " + quote(file.string()) + " --json");
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.err;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    expect_info_fields(j);
    EXPECT_EQ(j["nodes"], e["nodes"]) << name;
    EXPECT_EQ(j["mesh_nodes"], e["mesh_nodes"]) << name;
    EXPECT_EQ(j["meshes"], e["meshes"]) << name;
    EXPECT_EQ(j["primitives"], e["primitives"]) << name;
    EXPECT_EQ(j["mesh_triangles"], e["triangles_unique"]) << name;
    EXPECT_EQ(j["scene_triangles"], e["triangles_instanced"]) << name;
    for (int k = 0; k < 3; ++k) {
      const double lo = j["bounds"]["min"][k].get<double>();
      const double hi = j["bounds"]["max"][k].get<double>();
      EXPECT_TRUE(std::isfinite(lo) && std::isfinite(hi) && lo <= hi) << name;
    }
    ++checked;
  }
  EXPECT_EQ(checked, 3);
}

TEST(CliInfo, GeneratedSceneAndTextOutput) {
  const RunResult r = run_cli("info gen:city:n=50,seed=1 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  expect_info_fields(j);
  EXPECT_GE(j["mesh_nodes"].get<int>(), 50);
  EXPECT_GT(j["scene_triangles"].get<long>(), 0);
  const RunResult text = run_cli("info gen:city:n=50,seed=1");
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("triangles"), std::string::npos) << text.out;
}

TEST(CliInfo, BadFileIsOneErrorLineAndExit1) {
  CULLKIT_REQUIRE_SHARED_DATA(shared);
  const auto file = shared / "bad-gltf" / "validator" / "node" / "node_loop.gltf";
  const RunResult r = run_cli("info " + quote(file.string()) + " --json");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_EQ(r.err.rfind("error: " + file.string() + ": nodes[", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;

  const RunResult missing = run_cli("info /nonexistent/none.gltf");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_EQ(missing.err.rfind("error: /nonexistent/none.gltf: ", 0), 0u) << missing.err;
  const RunResult bad_spec = run_cli("info gen:nosuchgenerator:n=10");
  EXPECT_EQ(bad_spec.exit_code, 1) << bad_spec.err;
}

TEST(CliInfo, UsageErrorsExit2) {
  EXPECT_EQ(run_cli("info").exit_code, 2);
  EXPECT_EQ(run_cli("info gen:city:n=10 --no-such-flag").exit_code, 2);
}

}  // namespace
