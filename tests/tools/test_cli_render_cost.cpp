// What culling saved the renderer: `render --stats` and `bench` report the shaded draw time of
// the kept set and of the whole scene; the derived figures (saved fraction, the Markdown's
// pooled cell) must follow from the reported times.
#include "cli_util.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace {

using cullkit::test::csv_fields;
using cullkit::test::run_cli;
using cullkit::test::slurp;
using cullkit::test::split;
using cullkit::test::TempDir;

TEST(CliRenderCost, RenderStatsReportKeptAndWholeSceneDrawTimes) {
  TempDir dir("cost");
  const std::string stats = dir.file("s.json");
  const auto r = run_cli(
      "render gen:city:n=900,seed=1 --camera eye=0,30,0:target=80,5,40:fovy=50 --size 320x200"
      " --samples 1 --cull frustum --out '" +
          dir.file("a.png") + "' --stats '" + stats + "'",
      dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(slurp(stats));
  const double kept = j.at("render_kept_ms").get<double>();
  const double all = j.at("render_all_ms").get<double>();
  EXPECT_GT(kept, 0.0);
  EXPECT_GT(all, 0.0);
  EXPECT_NEAR(j.at("render_saved").get<double>(), 1.0 - kept / all, 1e-9);
  EXPECT_NE(r.out.find("culling saved"), std::string::npos) << r.out;
  // Without --stats nothing extra is drawn or printed.
  const auto plain = run_cli("render gen:city:n=100 --size 64x48 --out '" + dir.file("b.png") + "'", dir);
  ASSERT_EQ(plain.code, 0) << plain.err;
  EXPECT_EQ(plain.out.find("culling saved"), std::string::npos) << plain.out;
}

TEST(CliRenderCost, BenchTableCellFollowsTheCsv) {
  TempDir dir("cost");
  const std::string csv = dir.file("b.csv");
  const auto r =
      run_cli("bench gen:city:n=400 --frames 5 --structure bvh --size 160x96 --csv '" + csv + "'", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lines = split(slurp(csv), '\n');
  ASSERT_EQ(lines.size(), 6u);
  const auto header = split(lines[0], ',');
  const auto col = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const std::size_t kept_col = col("raster_ms");
  const std::size_t all_col = col("raster_all_ms");
  ASSERT_LT(all_col, header.size());
  std::vector<double> ratio;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto f = csv_fields(lines[i]);  // keeps trailing empty fields
    ASSERT_EQ(f.size(), header.size()) << lines[i];
    EXPECT_GT(std::stod(f[all_col]), 0.0) << lines[i];
    ratio.push_back(std::stod(f[kept_col]) / std::stod(f[all_col]));
  }
  // The Markdown row's last cell: "S% (X.XXx)" from the median per-frame ratio (5 frames: the
  // middle one).
  std::sort(ratio.begin(), ratio.end());
  const std::string row = r.out.substr(r.out.find("| city:n=400 | bvh |"));
  const std::string line = row.substr(0, row.find('\n'));
  const auto cells = split(line, '|');
  const std::string saved = cells[cells.size() - 1];
  ASSERT_NE(saved.find('%'), std::string::npos) << line;
  EXPECT_NEAR(std::stod(saved), 100.0 * (1.0 - ratio[2]), 0.11) << line;
  EXPECT_NE(r.out.find("render time saved (speed-up)"), std::string::npos);
}

}  // namespace
