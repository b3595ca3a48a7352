// `cullkit bench`: CSV, Markdown and plot outputs with the documented fields, frames-out PNGs,
// validation against the oracle, and error exit codes.
#include "cli_util.hpp"
#include "test_data.hpp"

#include <cullkit/culling/culler.hpp>
#include <cullkit/scene/open_scene.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include <sstream>

namespace {

using cullkit::test::csv_fields;
using cullkit::test::line_count;
using cullkit::test::one_line_error;
using cullkit::test::png_size;
using cullkit::test::run_cli;
using cullkit::test::slurp;
using cullkit::test::split;
using cullkit::test::TempDir;

TEST(CliBench, OutputsHoldTheDocumentedFields) {
  TempDir dir("bench");
  const std::string csv = dir.file("b.csv");
  const std::string md = dir.file("b.md");
  const std::string plot = dir.file("b.png");
  const std::string frames = dir.file("frames");
  const auto r = run_cli(
      "bench gen:city:n=300,seed=1 gen:rooms:n=200,seed=1 --frames 6 --structure bvh,flat"
      " --cull frustum,portal,occlusion --size 160x96 --validate --csv '" +
          csv + "' --md '" + md + "' --plot '" + plot + "' --frames-out '" + frames + "' --every 3",
      dir);
  ASSERT_EQ(r.code, 0) << r.err;
  // stderr is a file here, not a terminal: one plain line per scene and no bar redraws.
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("bench: city:n=300,seed=1: 2 structures x 6 frames done"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("bench: rooms:n=200,seed=1: 2 structures x 6 frames done"), std::string::npos)
      << r.err;
  // CSV: header + 2 scenes x 2 structures x 6 frames.
  const auto lines = split(slurp(csv), '\n');
  ASSERT_EQ(lines.size(), 1u + 24u);
  const auto header = split(lines[0], ',');
  const std::vector<std::string> expected = {"scene",
                                             "structure",
                                             "frame",
                                             "build_ms",
                                             "bytes",
                                             "objects",
                                             "frustum_ms",
                                             "portal_ms",
                                             "backface_ms",
                                             "occlusion_ms",
                                             "cull_ms",
                                             "objects_kept",
                                             "clusters_kept",
                                             "triangles_kept",
                                             "frustum_culled",
                                             "portal_culled",
                                             "backface_culled",
                                             "occlusion_culled",
                                             "raster_ms",
                                             "oracle_visible",
                                             "false_culls",
                                             "tightness",
                                             "frustum_survivors",
                                             "hidden_survivors",
                                             "occlusion_share",
                                             "cluster_frustum_survivors",
                                             "cluster_hidden_survivors",
                                             "cluster_occlusion_culled",
                                             "cluster_occlusion_share",
                                             "clusters",
                                             "triangles",
                                             "frustum_clusters_culled",
                                             "portal_clusters_culled",
                                             "backface_clusters_culled",
                                             "occlusion_clusters_culled",
                                             "frustum_triangles_culled",
                                             "portal_triangles_culled",
                                             "backface_triangles_culled",
                                             "occlusion_triangles_culled",
                                             "raster_all_ms",
                                             "time",
                                             "update_ms"};
  ASSERT_EQ(header, expected);
  std::map<std::string, double> bytes;                         // scene/structure -> bytes column
  std::map<std::string, double> pooled_hidden, pooled_culled;  // scene/structure -> sums
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto f = csv_fields(lines[i]);
    ASSERT_EQ(f.size(), expected.size()) << lines[i];
    EXPECT_TRUE(f[0] == "city:n=300,seed=1" || f[0] == "rooms:n=200,seed=1") << f[0];
    const double objects = std::stod(f[5]);
    const double kept = std::stod(f[11]);
    EXPECT_GT(objects, 0.0);
    EXPECT_LE(kept, objects);
    EXPECT_GE(std::stod(f[10]), 0.0);
    EXPECT_GE(std::stod(f[18]), 0.0) << "raster_ms";
    EXPECT_GE(std::stod(f[39]), 0.0) << "raster_all_ms";
    EXPECT_EQ(f[20], "0") << "false culls in " << lines[i];
    const double tight = std::stod(f[21]);
    EXPECT_GE(tight, 0.0);
    EXPECT_LE(tight, 1.0);
    double culled = 0.0;
    for (int k = 14; k <= 17; ++k) culled += std::stod(f[static_cast<std::size_t>(k)]);
    EXPECT_EQ(culled + kept, objects) << "every object is kept or culled by one stage: " << lines[i];
    bytes[f[0] + "/" + f[1]] = std::stod(f[4]);
    // Occlusion share: S = objects - frustum culled, H <= S, occlusion culled <= H, share = C / H.
    const double survivors = std::stod(f[22]), hidden = std::stod(f[23]);
    EXPECT_EQ(survivors, objects - std::stod(f[14])) << lines[i];
    EXPECT_LE(hidden, survivors) << lines[i];
    EXPECT_LE(std::stod(f[17]), hidden) << lines[i];
    if (hidden > 0) {
      EXPECT_NEAR(std::stod(f[24]), std::stod(f[17]) / hidden, 1e-5) << lines[i];
    } else {
      EXPECT_EQ(f[24], "") << lines[i];
    }
    // Clusters and triangles per stage: every triangle is kept or culled by exactly one stage.
    const double triangles = std::stod(f[30]);
    double triangles_culled = 0.0;
    for (int k = 35; k <= 38; ++k) triangles_culled += std::stod(f[static_cast<std::size_t>(k)]);
    EXPECT_GT(triangles, 0.0) << lines[i];
    EXPECT_EQ(triangles_culled + std::stod(f[13]), triangles) << lines[i];
    EXPECT_EQ(f[29], "0") << "no clustered meshes: " << lines[i];
    for (int k = 31; k <= 34; ++k) EXPECT_EQ(f[static_cast<std::size_t>(k)], "0") << lines[i];
    pooled_hidden[f[0] + "/" + f[1]] += hidden;
    pooled_culled[f[0] + "/" + f[1]] += std::stod(f[17]);
    EXPECT_EQ(f[25], "0") << "no clustered meshes: " << lines[i];
    EXPECT_EQ(f[28], "") << lines[i];
  }
  // `bytes` is the structure's size as the library reports it (not the context's scratch).
  for (const char* spec : {"city:n=300,seed=1", "rooms:n=200,seed=1"}) {
    const cullkit::Scene scene = cullkit::open_scene(std::string("gen:") + spec);
    for (const auto structure : {cullkit::CullStructure::bvh, cullkit::CullStructure::flat}) {
      cullkit::CullerConfig cfg;
      cfg.stages = cullkit::CullStage::frustum | cullkit::CullStage::portal | cullkit::CullStage::occlusion;
      cfg.structure = structure;
      const cullkit::Culler c = cullkit::Culler::build(scene, cfg);
      const std::string key = std::string(spec) + "/" + cullkit::to_string(structure);
      EXPECT_EQ(bytes[key], static_cast<double>(c.structure_bytes())) << key;
    }
    EXPECT_GT(bytes[std::string(spec) + "/bvh"], bytes[std::string(spec) + "/flat"]) << spec;
  }
  // Markdown: header, separator, one row per scene x structure.
  const std::string mdtext = slurp(md);
  std::size_t rows = 0;
  for (const auto& l : split(mdtext, '\n')) rows += l.rfind("| ", 0) == 0 ? 1 : 0;
  EXPECT_EQ(rows, 1u + 4u);
  EXPECT_NE(mdtext.find("build ms"), std::string::npos);
  EXPECT_NE(mdtext.find("false culls"), std::string::npos);
  EXPECT_NE(mdtext.find("| city:n=300,seed=1 | bvh |"), std::string::npos);
  EXPECT_NE(mdtext.find("occlusion share (culled/hidden)"), std::string::npos);
  // Each row's pooled share cell is the CSV's culled / hidden summed over frames.
  for (const auto& [key, hidden] : pooled_hidden) {
    const auto slash = key.find('/');
    const std::string row = "| " + key.substr(0, slash) + " | " + key.substr(slash + 1) + " |";
    const auto at = mdtext.find(row);
    ASSERT_NE(at, std::string::npos) << row;
    const std::string line = mdtext.substr(at, mdtext.find('\n', at) - at);
    char cell[96];
    std::snprintf(cell, sizeof cell, "%.1f%% (%.0f/%.0f)", 100.0 * pooled_culled[key] / hidden,
                  pooled_culled[key], hidden);
    EXPECT_NE(line.find(cell), std::string::npos) << line << " lacks " << cell;
    EXPECT_GT(hidden, 0.0) << key;
  }
  EXPECT_EQ(png_size(plot), std::make_pair(1000, 640));
  EXPECT_GT(cullkit::test::decode_png(plot).distinct_colors(), 4u);
  // frames-out: frames 0 and 3 of each run.
  std::size_t pngs = 0;
  for (const auto& e : std::filesystem::directory_iterator(frames)) {
    EXPECT_EQ(png_size(e.path()), std::make_pair(160, 96)) << e.path();
    ++pngs;
  }
  EXPECT_EQ(pngs, 8u);
}

// On one large clustered mesh the object columns say "100% kept" whatever the stages do; the
// cluster and triangle columns show what they culled.
TEST(CliBench, ClusterAndTriangleColumnsOnAClusteredScene) {
  CULLKIT_REQUIRE_SHARED_DATA(data);
  const auto scene = data / "scenes" / "Sauerbraten_zdm2" / "zdm2.glb";
  if (!std::filesystem::exists(scene)) GTEST_SKIP() << scene << " missing";
  TempDir dir("bench");
  const std::string csv = dir.file("z.csv");
  const auto r =
      run_cli("bench '" + scene.string() +
                  "' --frames 3 --structure bvh --cull frustum,backface,occlusion --size 160x96 --no-raster"
                  " --csv '" +
                  csv + "'",
              dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lines = split(slurp(csv), '\n');
  ASSERT_EQ(lines.size(), 4u);
  double clusters_culled = 0.0;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto f = csv_fields(lines[i]);
    ASSERT_EQ(f.size(), 42u);
    const double clusters = std::stod(f[29]);
    EXPECT_GT(clusters, 0.0);
    double culled = 0.0;
    for (int k = 31; k <= 34; ++k) culled += std::stod(f[static_cast<std::size_t>(k)]);
    EXPECT_LE(culled + std::stod(f[12]), clusters) << lines[i];
    clusters_culled += culled;
    double triangles_culled = 0.0;
    for (int k = 35; k <= 38; ++k) triangles_culled += std::stod(f[static_cast<std::size_t>(k)]);
    EXPECT_EQ(triangles_culled + std::stod(f[13]), std::stod(f[30])) << lines[i];
  }
  EXPECT_GT(clusters_culled, 0.0) << "the stages cull clusters of the one big mesh";
  // The table's cluster and triangle columns are filled (not n/a).
  const std::string row = r.out.substr(r.out.find("| zdm2 | bvh |"));
  EXPECT_EQ(std::count(row.begin(), row.begin() + static_cast<long>(row.find('\n')), '|'), 31) << row;
  EXPECT_EQ(row.substr(0, row.find('\n')).find("| n/a | n/a | n/a | n/a | n/a |"), std::string::npos) << row;
}

// The progress bar redraws with carriage returns only on a terminal (`script` provides one).
TEST(CliBench, ProgressBarOnlyOnATerminal) {
  TempDir dir("bench");
  const std::string args = "bench gen:city:n=100 --frames 4 --structure bvh,flat --no-raster --size 64x48";
  const auto logged = run_cli(args, dir);
  ASSERT_EQ(logged.code, 0) << logged.err;
  EXPECT_EQ(logged.err.find('\r'), std::string::npos) << logged.err;
  EXPECT_EQ(cullkit::test::line_count(logged.err), 1u) << "one line per scene: " << logged.err;
  if (std::system("command -v script >/dev/null 2>&1") != 0) GTEST_SKIP() << "no script(1) for a terminal";
  const std::string log = dir.file("tty.log");
  const std::string cmd = "script -qec \"'" + std::string(CULLKIT_CLI_PATH) + "' " + args +
                          " >/dev/null\" '" + log + "' >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string tty = slurp(log);
  EXPECT_NE(tty.find('\r'), std::string::npos) << "a terminal gets the redrawn bar: " << tty;
  EXPECT_NE(tty.find("100%"), std::string::npos) << tty;
}

TEST(CliBench, PathFileIsUsed) {
  TempDir dir("bench");
  const std::string path = dir.file("p.json");
  {
    std::ofstream(path) << R"({"format": "cullkit-camera-path", "version": 1, "spline": "c1_catmull_rom",
    "closed": false, "look": "target", "target": [0, 0, 0], "up": [0, 1, 0], "fovy_deg": 60,
    "waypoints": [[500, 40, 500], [400, 40, 500], [300, 40, 400]]})";
  }
  const std::string csv = dir.file("b.csv");
  const auto r = run_cli("bench gen:city:n=500 --path '" + path +
                             "' --frames 3 --structure graph --no-raster --csv '" + csv + "'",
                         dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(line_count(slurp(csv)), 4u);
  // Without --validate the oracle and occlusion-share columns are empty, the table says n/a.
  const auto lines = split(slurp(csv), '\n');
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto f = csv_fields(lines[i]);
    ASSERT_EQ(f.size(), 42u) << lines[i];
    for (std::size_t k = 19; k < 29; ++k) EXPECT_EQ(f[k], "") << k << ": " << lines[i];
    EXPECT_EQ(f[39], "") << "--no-raster leaves raster_all_ms empty: " << lines[i];
    EXPECT_EQ(f[40] + f[41], "") << "time and update_ms are empty without --animate: " << lines[i];
  }
  EXPECT_NE(r.out.find("| n/a | n/a | n/a |"), std::string::npos) << r.out;
}

TEST(CliBench, BadInputAndUsage) {
  TempDir dir("bench");
  const std::string path = dir.file("bad.json");
  { std::ofstream(path) << R"({"format": "cullkit-camera-path", "version": 1, "waypoints": [[0,0,0]]})"; }
  auto r = run_cli("bench gen:city:n=50 --path '" + path + "' --frames 2", dir);
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(one_line_error(r.err)) << r.err;
  { std::ofstream(path) << "{not json"; }
  r = run_cli("bench gen:city:n=50 --path '" + path + "' --frames 2", dir);
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(one_line_error(r.err)) << r.err;
  r = run_cli("bench '" + dir.file("none.glb") + "' --frames 2", dir);
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(one_line_error(r.err)) << r.err;
  r = run_cli("bench gen:city:n=50 --frames 2 --structure bogus", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(one_line_error(r.err)) << r.err;
  r = run_cli("bench gen:city:n=50 --frames 0", dir);
  EXPECT_EQ(r.code, 2);
  r = run_cli("bench --frames 3", dir);
  EXPECT_EQ(r.code, 2);
}

}  // namespace
