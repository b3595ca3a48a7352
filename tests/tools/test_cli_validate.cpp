// `cullkit validate`: JSON fields, zero false culls on a generated scene, usage errors.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <memory>
#include <string>

#include <sys/wait.h>

namespace {

struct Result {
  int code;
  std::string out;
};

Result run(const std::string& args) {
  const std::string cmd = std::string(CULLKIT_CLI_PATH) + " " + args + " 2>/dev/null";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  std::string out;
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), static_cast<int>(buf.size()), pipe.get()) != nullptr) out += buf.data();
  const int status = pclose(pipe.release());
  return {WEXITSTATUS(status), out};
}

TEST(CliValidate, JsonFieldsAndNoFalseCulls) {
  const Result r =
      run("validate gen:rooms:n=300,seed=2 --views 12 --seed 3 --size 64x48 --cull "
          "frustum,portal,occlusion,backface --structure graph --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.contains("per_view"));
  ASSERT_EQ(j["per_view"].size(), 12u);
  const auto& t = j["total"];
  for (const char* k :
       {"views", "objects", "oracle_visible", "kept", "false_culls", "tightness", "cull_ms_median"}) {
    EXPECT_TRUE(t.contains(k)) << k;
  }
  EXPECT_EQ(t["views"].get<int>(), 12);
  EXPECT_EQ(t["false_culls"].get<int>(), 0);
  EXPECT_GE(t["kept"].get<long long>(), t["oracle_visible"].get<long long>());
  EXPECT_GT(t["tightness"].get<double>(), 0.0);
  for (const auto& v : j["per_view"]) {
    EXPECT_TRUE(v.contains("oracle_visible") && v.contains("kept") && v.contains("false_culls") &&
                v.contains("tightness"));
  }
}

TEST(CliValidate, UsageErrors) {
  EXPECT_EQ(run("validate gen:city:n=50 --cull frustum,bogus").code, 2);
  EXPECT_EQ(run("validate gen:city:n=50 --structure nonsense").code, 2);
  EXPECT_EQ(run("validate gen:city:n=50 --size 0x5").code, 2);
  EXPECT_EQ(run("validate /nonexistent/file.gltf").code, 1);
}

TEST(CliValidate, TextOutput) {
  const Result r = run("validate gen:city:n=200,seed=1 --views 4 --size 48x32 --cull frustum,occlusion");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("total:"), std::string::npos);
  EXPECT_NE(r.out.find("false_culls 0"), std::string::npos);
}

}  // namespace
