// `cullkit render`: PNGs of the asked size with content, the stats JSON, and error exit codes.
#include "cli_util.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

using cullkit::test::decode_png;
using cullkit::test::one_line_error;
using cullkit::test::png_size;
using cullkit::test::run_cli;
using cullkit::test::slurp;
using cullkit::test::TempDir;

TEST(CliRender, DefaultsFrameTheSceneAndWriteStats) {
  TempDir dir("render");
  const std::string png = dir.file("city.png");
  const std::string stats = dir.file("city.json");
  const auto r =
      run_cli("render gen:city:n=400,seed=2 --size 400x240 --out '" + png + "' --stats '" + stats + "'", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(png_size(png), std::make_pair(400, 240));
  const auto img = decode_png(png);
  EXPECT_EQ(img.width, 400);
  EXPECT_GT(img.distinct_colors(), 50u) << "a shaded, anti-aliased picture has many colours";
  const auto j = nlohmann::json::parse(slurp(stats));
  for (const char* key :
       {"objects", "objects_visible", "triangles_visible", "total_ms", "build_ms", "structure", "cull"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  for (const char* stage : {"frustum", "portal", "backface", "occlusion"}) {
    const auto& s = j.at("stages").at(stage);
    for (const char* key : {"objects_tested", "objects_culled", "triangles_culled", "ms"}) {
      EXPECT_TRUE(s.contains(key)) << stage << "." << key;
    }
    EXPECT_LE(s.at("objects_culled").get<std::uint64_t>(), s.at("objects_tested").get<std::uint64_t>());
  }
  EXPECT_EQ(j.at("objects").get<std::uint64_t>(), 401u);
  EXPECT_LE(j.at("objects_visible").get<std::uint64_t>(), 401u);
  // The default camera frames the whole scene: the frustum stage culls nothing.
  EXPECT_EQ(j.at("stages").at("frustum").at("objects_culled").get<std::uint64_t>(), 0u);
}

// `--stats` reports what drawing cost: render_ms and each view's raster counters. Without ghosts
// the camera view draws exactly the kept triangles, so the counters show what culling saved.
TEST(CliRender, StatsReportRenderTimeAndRasterCounters) {
  TempDir dir("render");
  const std::string stats = dir.file("s.json");
  const std::string cam = " --camera eye=0,30,0:target=80,5,40:fovy=50 --size 320x200 --samples 1";
  auto r =
      run_cli("render gen:city:n=900,seed=1" + cam + " --cull frustum --no-ghosts --view camera --out '" +
                  dir.file("a.png") + "' --stats '" + stats + "'",
              dir);
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = nlohmann::json::parse(slurp(stats));
  EXPECT_GT(j.at("render_ms").get<double>(), 0.0);
  const auto& c = j.at("render").at("camera");
  for (const char* key : {"ms", "triangles", "triangles_culled", "triangles_drawn", "lines"}) {
    EXPECT_TRUE(c.contains(key)) << key;
  }
  EXPECT_EQ(j.at("render").at("top"), nullptr) << "--view camera draws no bird's-eye view";
  EXPECT_EQ(c.at("triangles").get<std::uint64_t>(), j.at("triangles_visible").get<std::uint64_t>());
  EXPECT_LE(c.at("triangles_drawn").get<std::uint64_t>(), c.at("triangles").get<std::uint64_t>());
  EXPECT_LE(c.at("ms").get<double>(), j.at("render_ms").get<double>());
  const std::uint64_t culled_triangles = c.at("triangles").get<std::uint64_t>();
  r = run_cli("render gen:city:n=900,seed=1" + cam + " --cull none --no-ghosts --out '" + dir.file("b.png") +
                  "' --stats '" + stats + "'",
              dir);
  ASSERT_EQ(r.code, 0) << r.err;
  j = nlohmann::json::parse(slurp(stats));
  EXPECT_GT(j.at("render").at("camera").at("triangles").get<std::uint64_t>(), 2 * culled_triangles)
      << "without culling the renderer gets every triangle";
  EXPECT_GT(j.at("render").at("top").at("triangles").get<std::uint64_t>(), 0u);
}

TEST(CliRender, ExplicitCameraViewsAndStructures) {
  TempDir dir("render");
  const std::string cam = "eye=0,30,0:target=80,5,40:fovy=50";
  for (const char* view : {"camera", "top", "both"}) {
    const std::string png = dir.file(std::string(view) + ".png");
    const std::string stats = dir.file(std::string(view) + ".json");
    const auto r =
        run_cli("render gen:city:n=900,seed=1 --camera " + cam + " --size 300x200 --view " + view +
                    " --cull frustum,occlusion --structure flat --overlay cells,frustum,bounds --samples 1"
                    " --out '" +
                    png + "' --stats '" + stats + "'",
                dir);
    ASSERT_EQ(r.code, 0) << view << ": " << r.err;
    EXPECT_EQ(png_size(png), std::make_pair(300, 200)) << view;
    const auto j = nlohmann::json::parse(slurp(stats));
    // Looking from the middle of the city towards one corner: the frustum stage culls objects.
    EXPECT_GT(j.at("stages").at("frustum").at("objects_culled").get<std::uint64_t>(), 100u);
    EXPECT_EQ(j.at("cull"), "frustum,occlusion");
    EXPECT_EQ(j.at("structure"), "flat");
  }
  // Rooms: portal stage with the camera inside a room.
  const std::string png = dir.file("rooms.png");
  const auto r =
      run_cli("render gen:rooms:n=300,seed=1 --cull portal,frustum --size 256x160 --out '" + png + "'", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(png_size(png), std::make_pair(256, 160));
}

// The bird's-eye `cells` overlay draws the index's nodes, and `occluders` the occluders the
// occlusion stage drew: each changes the picture exactly when there is something to draw.
TEST(CliRender, CellsAndOccluderOverlaysChangeThePicture) {
  TempDir dir("render");
  const std::string base =
      "render gen:city:n=900,seed=1 --camera eye=0,30,0:target=80,5,40:fovy=50"
      " --size 640x400 --samples 1 --no-ghosts ";
  auto render = [&](const std::string& args, const std::string& name) {
    const std::string png = dir.file(name + ".png");
    const auto r = run_cli(base + args + " --out '" + png + "'", dir);
    EXPECT_EQ(r.code, 0) << args << ": " << r.err;
    return decode_png(png);
  };
  // Cells: a BVH and an octree draw their node boxes; the flat array has none (no portal cells
  // in a city), so its picture is unchanged.
  for (const char* st : {"bvh", "octree", "kdtree"}) {
    const auto none = render(std::string("--view top --cull frustum --overlay none --structure ") + st,
                             std::string(st) + "-none");
    const auto cells = render(std::string("--view top --cull frustum --overlay cells --structure ") + st,
                              std::string(st) + "-cells");
    const auto deep =
        render(std::string("--view top --cull frustum --overlay cells --cell-depth 8 --structure ") + st,
               std::string(st) + "-deep");
    EXPECT_GT(differing_pixels(none, cells), 500u) << st << ": the cells overlay drew nothing";
    EXPECT_GT(differing_pixels(cells, deep), 100u) << st << ": --cell-depth changed nothing";
  }
  EXPECT_EQ(
      differing_pixels(render("--view top --cull frustum --overlay none --structure flat", "flat-none"),
                       render("--view top --cull frustum --overlay cells --structure flat", "flat-cells")),
      0u)
      << "a flat array has no cells to draw";
  // Occluders: drawn in both views when the occlusion stage ran, nothing without it.
  for (const char* view : {"camera", "top"}) {
    const std::string v = std::string("--view ") + view + " --structure bvh ";
    const auto none = render(v + "--cull frustum,occlusion --overlay none", std::string(view) + "-occ-none");
    const auto occ = render(v + "--cull frustum,occlusion --overlay occluders", std::string(view) + "-occ");
    EXPECT_GT(differing_pixels(none, occ), 200u) << view << ": the occluders overlay drew nothing";
    EXPECT_EQ(
        differing_pixels(render(v + "--cull frustum --overlay none", std::string(view) + "-f-none"),
                         render(v + "--cull frustum --overlay occluders", std::string(view) + "-f-occ")),
        0u)
        << view << ": occluders drawn although the occlusion stage did not run";
  }
}

TEST(CliRender, UsageErrorsExitTwo) {
  TempDir dir("render");
  const std::string png = dir.file("x.png");
  for (const std::string& bad :
       {std::string("--size 0x10"), std::string("--size 12"), std::string("--camera eye=1,2:target=0,0,0"),
        std::string("--camera eye=1,1,1:target=1,1,1"),
        std::string("--camera eye=0,0,0:target=0,1,0:up=0,1,0"), std::string("--camera fish=1"),
        std::string("--cull frustum,magic"), std::string("--structure tree"), std::string("--view side"),
        std::string("--overlay sparkles"), std::string("--samples 3"), std::string("--cell-depth 99")}) {
    const auto r = run_cli("render gen:city:n=20 " + bad + " --out '" + png + "'", dir);
    EXPECT_EQ(r.code, 2) << bad << ": " << r.err;
    EXPECT_TRUE(one_line_error(r.err)) << bad << ": " << r.err;
  }
  EXPECT_EQ(run_cli("render gen:city:n=20", dir).code, 2);  // --out missing
}

TEST(CliRender, BadFilesExitOneWithOneLine) {
  TempDir dir("render");
  const std::string png = dir.file("x.png");
  const std::string junk = dir.file("junk.glb");
  { std::ofstream(junk) << "this is not a glTF file"; }
  for (const std::string& scene : {junk, dir.file("missing.gltf"), std::string("gen:city:n=0")}) {
    const auto r = run_cli("render '" + scene + "' --out '" + png + "'", dir);
    EXPECT_EQ(r.code, 1) << scene << ": " << r.err;
    EXPECT_TRUE(one_line_error(r.err)) << scene << ": " << r.err;
  }
  const auto r =
      run_cli("render gen:city:n=20 --size 64x64 --out '" + dir.file("no/such/dir/x.png") + "'", dir);
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(one_line_error(r.err)) << r.err;
}

}  // namespace
