// `cullkit raster`: fill-rate JSON, --compare-embree JSON and exit codes.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_util.hpp"
#include "test_data.hpp"

#include <filesystem>
#include <fstream>
#include <string>

namespace {

using cullkit::test::run_cli_stdout;

TEST(CliRaster, FillRateJson) {
  CULLKIT_REQUIRE_SHARED_DATA(data);
  const auto r = run_cli_stdout("raster " + (data / "bench" / "tri-large-10k.f32").string() +
                                " --size 256x128 --threads 1 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["triangles"], 10000);
  EXPECT_EQ(j["size"], "256x128");
  EXPECT_EQ(j["rasterizer"], "depth_rasterizer");
  EXPECT_EQ(j["threads"], 1);
  EXPECT_GT(j["median_ms"].get<double>(), 0.0);
  EXPECT_GT(j["mtris_per_s"].get<double>(), 0.0);
}

TEST(CliRaster, OcclusionFillRateJson) {
  CULLKIT_REQUIRE_SHARED_DATA(data);
  const auto r = run_cli_stdout("raster " + (data / "bench" / "tri-large-10k.f32").string() +
                                " --size 256x128 --occlusion --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["triangles"], 10000);
  EXPECT_EQ(j["rasterizer"], "occlusion_buffer");
  EXPECT_EQ(j["threads"], 1);
  EXPECT_GT(j["mtris_per_s"].get<double>(), 0.0);
  // The occlusion buffer's side limit is a usage error.
  EXPECT_EQ(run_cli_stdout("raster " + (data / "bench" / "tri-large-10k.f32").string() +
                           " --size 5000x64 --occlusion")
                .code,
            2);
}

TEST(CliRaster, MaskedFillCoversNoMoreThanThePerPixelBuffer) {
  CULLKIT_REQUIRE_SHARED_DATA(data);
  const std::string base =
      "raster " + (data / "bench" / "tri-medium-100k.f32").string() + " --size 512x256 --json";
  const auto masked = run_cli_stdout(base + " --masked");
  const auto pixels = run_cli_stdout(base + " --occlusion");
  ASSERT_EQ(masked.code, 0) << masked.out;
  ASSERT_EQ(pixels.code, 0) << pixels.out;
  const auto m = nlohmann::json::parse(masked.out), p = nlohmann::json::parse(pixels.out);
  EXPECT_EQ(m["rasterizer"], "masked_buffer");
  EXPECT_EQ(m["threads"], 1);
  // The same squares, merged into two layers per tile: never more, most of them.
  EXPECT_LE(m["covered_pixels"].get<long>(), p["covered_pixels"].get<long>());
  EXPECT_GT(m["covered_pixels"].get<long>(), p["covered_pixels"].get<long>() * 8 / 10);
  EXPECT_NE(run_cli_stdout(base + " --masked --occlusion").code, 0);
}

TEST(CliRaster, FillRateWorksWithoutSharedData) {
  // A generated file: two triangles.
  const auto path = std::filesystem::temp_directory_path() / "cullkit_cli_raster_two.f32";
  {
    std::ofstream f(path, std::ios::binary);
    const float v[24] = {-1, -1, 0, 1, 1, -1, 0, 1, 1, 1, 0, 1, -1, -1, 0, 1, 1, 1, 0, 1, -1, 1, 0, 1};
    f.write(reinterpret_cast<const char*>(v), sizeof v);
  }
  const auto r = run_cli_stdout("raster " + path.string() + " --size 64x32 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(nlohmann::json::parse(r.out)["triangles"], 2);
}

TEST(CliRaster, CompareEmbreeJson) {
  const auto r = run_cli_stdout("raster gen:city:n=40,seed=2 --compare-embree --views 2 --size 96x64 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["views"], 2);
  EXPECT_EQ(j["pixels"], 2 * 96 * 64);
  EXPECT_GE(j["agree_fraction"].get<double>(), 0.995);
  EXPECT_EQ(j["disagree_off_silhouette"], 0);
  EXPECT_EQ(j.size(), 4u);
}

TEST(CliRaster, ExitCodes) {
  EXPECT_EQ(run_cli_stdout("raster /nonexistent/file.f32 --size 64x64").code, 1);
  const auto bad = std::filesystem::temp_directory_path() / "cullkit_cli_raster_bad.f32";
  {
    std::ofstream f(bad, std::ios::binary);
    f << "12345";
  }
  EXPECT_EQ(run_cli_stdout("raster " + bad.string()).code, 1);
  EXPECT_EQ(run_cli_stdout("raster " + bad.string() + " --size 0x10").code, 2);
  EXPECT_EQ(run_cli_stdout("raster").code, 2);
}

}  // namespace
