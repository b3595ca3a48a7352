// The shared option parsers (tools/cli_parse.hpp) as every command sees them: `--cull` accepts
// the documented `all` and `none` everywhere and refuses empty and unknown names with the reason;
// numbers are strict (no wrap-around, no sign, no exponent); cameras outside float's reach are
// usage errors that say so.
#include "cli_util.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

using cullkit::test::one_line_error;
using cullkit::test::png_size;
using cullkit::test::run_cli;
using cullkit::test::slurp;
using cullkit::test::TempDir;

// Runs a command expected to be a usage error and checks the one-line reason.
void expect_usage(const std::string& args, const std::string& reason, const TempDir& dir) {
  const auto r = run_cli(args, dir);
  EXPECT_EQ(r.code, 2) << args << ": " << r.err;
  EXPECT_TRUE(one_line_error(r.err)) << args << ": " << r.err;
  EXPECT_NE(r.err.find(reason), std::string::npos) << args << ": '" << r.err << "' lacks '" << reason << "'";
}

TEST(CliOptions, CullAllAndNoneWorkInEveryCommand) {
  TempDir dir("options");
  for (const char* stages : {"all", "none", "frustum,occlusion"}) {
    const std::string s(stages);
    auto r = run_cli("validate gen:city:n=60,seed=1 --views 2 --size 48x32 --cull " + s, dir);
    EXPECT_EQ(r.code, 0) << s << ": " << r.err;
    r = run_cli(
        "render gen:city:n=60 --size 64x48 --samples 1 --cull " + s + " --out '" + dir.file("r.png") + "'",
        dir);
    EXPECT_EQ(r.code, 0) << s << ": " << r.err;
    r = run_cli("bench gen:city:n=60 --frames 2 --structure bvh --no-raster --size 48x32 --cull " + s, dir);
    EXPECT_EQ(r.code, 0) << s << ": " << r.err;
    r = run_cli("demo --scene gen:city:n=60 --size 64x48 --cull " + s, dir);
    EXPECT_EQ(r.code, 0) << s << ": " << r.err;
  }
  // `none` culls nothing: the oracle's visible set is a subset of everything kept.
  const auto r = run_cli("validate gen:city:n=60,seed=1 --views 2 --size 48x32 --cull none --json", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["total"]["kept"].get<long long>(), 2 * j["total"]["objects"].get<long long>());
}

TEST(CliOptions, CullRefusesEmptyAndUnknownNames) {
  TempDir dir("options");
  const std::string out = " --out '" + dir.file("x.png") + "'";
  for (const std::string& cmd :
       {std::string("validate gen:city:n=20 --views 1"),
        std::string("render gen:city:n=20 --size 32x32") + out, std::string("bench gen:city:n=20 --frames 1"),
        std::string("demo --scene gen:city:n=20")}) {
    expect_usage(cmd + " --cull ''", "empty stage list", dir);
    expect_usage(cmd + " --cull frustum,,occlusion", "empty stage name", dir);
    expect_usage(cmd + " --cull frustum,magic", "unknown stage 'magic'", dir);
    expect_usage(cmd + " --cull all,frustum", "unknown stage 'all'", dir);
    expect_usage(cmd + " --structure tree", "unknown structure 'tree'", dir);
  }
  expect_usage("render gen:city:n=20 --structure bvh,flat" + out, "render takes one structure", dir);
  expect_usage("validate gen:city:n=20 --structure all", "validate takes one structure", dir);
}

TEST(CliOptions, SizesAreStrict) {
  TempDir dir("options");
  const std::string out = " --out '" + dir.file("x.png") + "'";
  // 4294967360 wraps to 64 in a 32-bit int: it must be refused, not drawn at 64x64.
  expect_usage("render gen:city:n=20 --size 4294967360x4294967360" + out, "out of range [1, 16384]", dir);
  expect_usage("render gen:city:n=20 --size 16385x10" + out, "out of range", dir);
  expect_usage("render gen:city:n=20 --size -64x64" + out, "expected WxH", dir);
  expect_usage("render gen:city:n=20 --size 64x64x" + out, "expected WxH", dir);
  expect_usage("render gen:city:n=20 --size 6.4e1x64" + out, "expected WxH", dir);
  expect_usage("validate gen:city:n=20 --size 4294967360x48", "out of range", dir);
  expect_usage("bench gen:city:n=20 --size 0x48", "out of range", dir);
  const auto r = run_cli("render gen:city:n=20 --size 64x40 --samples 1" + out, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(png_size(dir.file("x.png")), std::make_pair(64, 40));
}

TEST(CliOptions, WholeNumbersAreStrict) {
  TempDir dir("options");
  for (const std::string& cmd : {std::string("validate gen:city:n=20 --views 1"),
                                 std::string("rays gen:city:n=20 --count 10 --structure bvh")}) {
    expect_usage(cmd + " --seed -1", "expected a whole number", dir);
    expect_usage(cmd + " --seed 18446744073709551616", "out of range [0, 18446744073709551615]", dir);
    expect_usage(cmd + " --seed 1e23", "expected a whole number", dir);
    expect_usage(cmd + " --seed 0x10", "expected a whole number", dir);
    EXPECT_EQ(run_cli(cmd + " --seed 18446744073709551615", dir).code, 0) << cmd;
  }
  expect_usage("validate gen:city:n=20 --views 0", "out of range", dir);
  expect_usage("validate gen:city:n=20 --views 1e3", "expected a whole number", dir);
  expect_usage("bench gen:city:n=20 --frames -2", "expected a whole number", dir);
  expect_usage("bench gen:city:n=20 --frames 4294967297", "out of range", dir);
  expect_usage("bench gen:city:n=20 --frames 2 --every 0", "out of range", dir);
  expect_usage("rays gen:city:n=20 --count 100000001", "out of range [1, 100000000]", dir);
  expect_usage("rays gen:city:n=20 --count -5", "expected a whole number", dir);
  // Different seeds give different views (the seed is used, not dropped).
  const auto a = run_cli("validate gen:city:n=200 --views 2 --seed 1 --json", dir);
  const auto b = run_cli("validate gen:city:n=200 --views 2 --seed 18446744073709551615 --json", dir);
  ASSERT_EQ(a.code, 0);
  ASSERT_EQ(b.code, 0);
  EXPECT_NE(nlohmann::json::parse(a.out)["per_view"][0]["camera"]["eye"],
            nlohmann::json::parse(b.out)["per_view"][0]["camera"]["eye"]);
}

// `rays --count` is refused before anything is loaded when its rays and hits cannot fit: here
// under a 1 GiB address-space limit, where 100M rays (about 10 GB) cannot.
TEST(CliOptions, RaysCountMustFitInMemory) {
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define CULLKIT_TEST_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(CULLKIT_TEST_ASAN)
  GTEST_SKIP() << "AddressSanitizer reserves more address space than the limit allows";
#else
  TempDir dir("options");
  const std::string out = dir.file("o.txt");
  const std::string err = dir.file("e.txt");
  const std::string cmd = "ulimit -v 1048576 && '" + std::string(CULLKIT_CLI_PATH) +
                          "' rays gen:city:n=20 --structure bvh --count 100000000 >'" + out + "' 2>'" + err +
                          "'";
  const int status = std::system(("sh -c \"" + cmd + "\"").c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2) << slurp(err);
  const std::string e = slurp(err);
  EXPECT_TRUE(one_line_error(e)) << e;
  EXPECT_NE(e.find("error: --count: 100000000 rays need"), std::string::npos) << e;
  EXPECT_NE(e.find("at most "), std::string::npos) << "states the limit: " << e;
  EXPECT_EQ(slurp(out), "") << "refused before casting anything";
#endif
}

TEST(CliOptions, CamerasOutsideFloatAreUsageErrors) {
  TempDir dir("options");
  const std::string cmd = "render gen:city:n=50 --size 64x48 --out '" + dir.file("x.png") + "' --camera ";
  expect_usage(cmd + "eye=1e30,0,0:target=0,0,0", "too far for float", dir);
  expect_usage(cmd + "eye=1e39,0,0:target=0,0,0", "out of float's range", dir);
  expect_usage(cmd + "eye=1e16,5,0:target=0,0,0", "too far for float (|x| <= 1e15)", dir);
  expect_usage(cmd + "eye=1e7,1,1:target=1e7,1,1.00001", "too close for float", dir);
  expect_usage(cmd + "eye=100,50,100:target=0,0,0:fovy=1e-30", "too small for float", dir);
  expect_usage(cmd + "eye=100,50,100:target=0,0,0:fovy=0.001", "too small for float", dir);
  expect_usage(cmd + "eye=100,50,100:target=0,0,0:fovy=180", "fovy must be in (0, 180)", dir);
  expect_usage(cmd + "eye=nan,0,0:target=0,0,0", "finite number", dir);
  expect_usage(cmd + "eye=1,2,3,4:target=0,0,0", "three numbers", dir);
  expect_usage(cmd + "gltf:-1", "expected a whole number", dir);
  // The same checks in every command that takes --camera.
  expect_usage("validate gen:city:n=50 --camera eye=1e30,0,0:target=0,0,0", "too far for float", dir);
  expect_usage("bench gen:city:n=50 --frames 1 --camera eye=0,0,0:target=1,0,0:fovy=1e-9", "too small", dir);
  expect_usage("demo --scene gen:city:n=50 --camera eye=-2e15,5,0:target=0,0,0", "too far for float", dir);
  // Far but representable cameras work: the fitted near plane sits halfway to the scene, so the
  // culler's near and far planes keep their precision and it keeps the whole (tiny) city.
  EXPECT_EQ(run_cli(cmd + "eye=1e5,300,1e5:target=0,0,0:fovy=0.5", dir).code, 0);
  for (const char* eye : {"1e6,1e6,1e6", "1e12,1e12,1e12"}) {
    const auto r =
        run_cli(std::string("validate gen:city:n=200 --size 96x64 --cull frustum --json --camera eye=") +
                    eye + ":target=0,0,0",
                dir);
    ASSERT_EQ(r.code, 0) << eye << ": " << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["total"]["kept"], j["total"]["objects"]) << eye << ": the whole city is in view";
  }
}

}  // namespace
