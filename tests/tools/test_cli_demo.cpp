// `cullkit demo`: statistics on stdout and the visualisation PNG.
#include "cli_util.hpp"

#include <gtest/gtest.h>

namespace {

using cullkit::test::decode_png;
using cullkit::test::one_line_error;
using cullkit::test::png_size;
using cullkit::test::run_cli;
using cullkit::test::TempDir;

TEST(CliDemo, PrintsStatisticsAndWritesThePicture) {
  TempDir dir("demo");
  const std::string png = dir.file("demo.png");
  const auto r = run_cli("demo --scene gen:city:n=2000,seed=1 --size 480x270 --out '" + png + "'", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* s : {"mesh instances 2001", "frustum", "occlusion", "kept", "wrote"}) {
    EXPECT_NE(r.out.find(s), std::string::npos) << s << " missing in\n" << r.out;
  }
  EXPECT_EQ(png_size(png), std::make_pair(480, 270));
  EXPECT_GT(decode_png(png).distinct_colors(), 50u);
}

TEST(CliDemo, WithoutOutputOnlyPrints) {
  TempDir dir("demo");
  const auto r = run_cli("demo --scene gen:rooms:n=200", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("portal"), std::string::npos);
  EXPECT_EQ(r.out.find("wrote"), std::string::npos);
}

TEST(CliDemo, Errors) {
  TempDir dir("demo");
  auto r = run_cli("demo --size 3 --out x.png", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(one_line_error(r.err)) << r.err;
  r = run_cli("demo --scene '" + dir.file("missing.glb") + "'", dir);
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(one_line_error(r.err)) << r.err;
}

}  // namespace
