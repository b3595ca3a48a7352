// `bench --video` and `render --path --video`: one animated WebP per flight, decoded here with
// libwebp's demux API: frame count and size, frames that change along the path, the counters
// text and the stage colours in every frame; and the usage errors.
#include "cli_util.hpp"
#include "webp_util.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace {

using cullkit::test::Animation;
using cullkit::test::changed_pixels;
using cullkit::test::count_pixels;
using cullkit::test::decode_webp_animation;
using cullkit::test::run_cli;
using cullkit::test::slurp;
using cullkit::test::TempDir;

// Near-white text (stb_easy_font glyphs in kText, 242) survives lossy coding as bright pixels;
// neither the sky, the buildings nor the panels' backgrounds are that bright in all channels.
bool bright(int r, int g, int b) {
  return r > 215 && g > 215 && b > 215;
}
// The frustum stage's blue (0.25, 0.55, 1.0) in the bird's-eye view.
bool frustum_blue(int r, int g, int b) {
  return b > 200 && b > r + 80 && b > g + 30;
}

TEST(CliVideo, BenchWritesTheFirstStructuresFlight) {
  TempDir dir("video");
  const std::string video = dir.file("flight.webp");
  const auto r = run_cli(
      "bench gen:city:n=400,seed=1 --frames 8 --structure bvh,flat --size 192x108 --video '" + video + "'",
      dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("bench: animation"), std::string::npos) << r.err;
  const Animation a = decode_webp_animation(slurp(video));
  ASSERT_EQ(a.rgba.size(), 8u) << "one frame per frame of the first structure's flight";
  // The camera panel is the flight's 192x108 viewport (62% of the width), the bird's-eye view
  // beside it.
  EXPECT_EQ(a.height, 108);
  EXPECT_EQ(std::lround(a.width * 0.62), 192) << a.width;
  EXPECT_EQ(a.loop_count, 0) << "loops forever";
  EXPECT_EQ(a.timestamps_ms.back(), 8 * 40) << "25 frames per second";
  // The orbit moves the camera: consecutive frames differ, and the first from the middle one.
  for (std::size_t k = 1; k < a.rgba.size(); ++k) {
    EXPECT_GT(changed_pixels(a, k - 1, k), 200u) << "frame " << k << " repeats frame " << k - 1;
  }
  const int camera_w = 192;
  for (std::size_t k = 0; k < a.rgba.size(); ++k) {
    // Counters box at the top left of the camera panel: text lines.
    EXPECT_GT(count_pixels(a, k, 0, 0, camera_w, 60, bright), 150u) << "no counters text in frame " << k;
    // Frustum-culled objects in blue in the bird's-eye view (the orbit never sees the whole city).
    EXPECT_GT(count_pixels(a, k, camera_w + 1, 0, a.width, a.height, frustum_blue), 5u)
        << "no frustum-culled objects in the bird's-eye view of frame " << k;
  }
}

TEST(CliVideo, RenderFliesAPathFile) {
  TempDir dir("video");
  const std::string path = dir.file("p.json");
  ASSERT_EQ(run_cli("path gen:city:n=300,seed=2 --out '" + path + "'", dir).code, 0);
  const std::string video = dir.file("r.webp");
  const std::string first = dir.file("first.png");
  const auto r =
      run_cli("render gen:city:n=300,seed=2 --path '" + path + "' --frames 5 --size 320x180 --samples 1" +
                  " --video '" + video + "' --out '" + first + "'",
              dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("5 frames"), std::string::npos) << r.out;
  const Animation a = decode_webp_animation(slurp(video));
  ASSERT_EQ(a.rgba.size(), 5u);
  EXPECT_EQ(a.width, 320);
  EXPECT_EQ(a.height, 180);
  EXPECT_GT(changed_pixels(a, 0, 2), 200u);
  for (std::size_t k = 0; k < a.rgba.size(); ++k) {
    EXPECT_GT(count_pixels(a, k, 0, 0, 200, 60, bright), 150u) << "no counters text in frame " << k;
  }
  // --out gets the first frame as a PNG of the same size.
  const auto png = cullkit::test::decode_png(first);
  EXPECT_EQ(png.width, 320);
  EXPECT_EQ(png.height, 180);
}

TEST(CliVideo, UsageAndOutputErrors) {
  TempDir dir("video");
  const std::string path = dir.file("p.json");
  ASSERT_EQ(run_cli("path gen:city:n=50 --out '" + path + "'", dir).code, 0);
  // --path and --video go together.
  auto r = run_cli("render gen:city:n=50 --path '" + path + "' --out '" + dir.file("a.png") + "'", dir);
  EXPECT_EQ(r.code, 2) << r.err;
  r = run_cli("render gen:city:n=50 --video '" + dir.file("a.webp") + "'", dir);
  EXPECT_EQ(r.code, 2) << r.err;
  r = run_cli("render gen:city:n=50 --path '" + path + "' --video '" + dir.file("a.webp") +
                  "' --camera eye=0,9,0:target=1,0,1",
              dir);
  EXPECT_EQ(r.code, 2) << r.err;
  r = run_cli("render gen:city:n=50 --path '" + path + "' --video '" + dir.file("a.webp") + "' --frames 0",
              dir);
  EXPECT_EQ(r.code, 2) << r.err;
  // An unwritable video is one error line naming the file, exit 1.
  r = run_cli(
      "bench gen:city:n=50 --frames 2 --structure flat --video '" + dir.file("no/such/dir/v.webp") + "'",
      dir);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("no/such/dir/v.webp"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("error: "), std::string::npos) << r.err;
}

}  // namespace

namespace {

// `render --path --video` draws the progress bar on a terminal (`script` provides one) and
// keeps a logged stderr free of redraws.
TEST(CliVideo, RenderProgressBarOnATerminal) {
  TempDir dir("video");
  const std::string path = dir.file("p.json");
  ASSERT_EQ(run_cli("path gen:city:n=60 --out '" + path + "'", dir).code, 0);
  const std::string args = "render gen:city:n=60 --path '" + path +
                           "' --frames 6 --size 160x90 --samples 1 --video '" + dir.file("v.webp") + "'";
  const auto logged = run_cli(args, dir);
  ASSERT_EQ(logged.code, 0) << logged.err;
  EXPECT_EQ(logged.err.find('\r'), std::string::npos) << logged.err;
  if (std::system("command -v script >/dev/null 2>&1") != 0) GTEST_SKIP() << "no script(1) for a terminal";
  const std::string log = dir.file("tty.log");
  std::string quoted;  // args inside script's double-quoted command
  for (char c : args) quoted += c == '"' ? std::string("\\\"") : std::string(1, c);
  const std::string cmd = "script -qec \"'" + std::string(CULLKIT_CLI_PATH) + "' " + quoted +
                          " >/dev/null\" '" + log + "' >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string tty = slurp(log);
  EXPECT_NE(tty.find('\r'), std::string::npos) << "a terminal gets the redrawn bar: " << tty;
  EXPECT_NE(tty.find("100%"), std::string::npos) << tty;
  EXPECT_NE(tty.find("frame 6"), std::string::npos) << tty;
}

}  // namespace
