#pragma once
// The outputs of `cullkit bench` from the flights' records: the per-frame CSV, the Markdown
// summary table, the plot and the HTML page (docs/cli.md lists every column).
#include "bench_flight.hpp"
#include "flight_video.hpp"

#include <cullkit/raster/framebuffer.hpp>

#include <string>
#include <vector>

namespace cullkit::cli {

/// The CSV document: header and one row per scene, structure and frame.
[[nodiscard]] std::string bench_csv(const std::vector<RunRecord>& runs, bool validate);
/// The Markdown table: header, separator and one row per scene and structure.
[[nodiscard]] std::string bench_markdown(const std::vector<RunRecord>& runs, bool validate);
/// False culls summed over every run and frame.
[[nodiscard]] std::uint64_t bench_false_culls(const std::vector<RunRecord>& runs);
/// The 1000x640 plot: cull ms, culled fraction and (with --validate) occlusion share per frame.
/// Series are labelled by structure, or by scene and structure when there are several scenes.
[[nodiscard]] Framebuffer bench_plot(const std::vector<RunRecord>& runs, bool several_scenes, bool validate,
                                     const std::string& title);

/// What the HTML report embeds besides the table (any part may be empty).
struct BenchHtmlMedia {
  std::string plot_png;            ///< The plot, PNG bytes.
  std::string video_webp;          ///< The animated flythrough, WebP bytes.
  int video_width{0};              ///< Its pixels (also the stills').
  int video_height{0};             ///< Its pixels.
  std::string video_caption;       ///< What the animation shows (scene, structure, frames).
  std::vector<VideoStill> stills;  ///< A few frames of the animation, PNG.
};
/// The self-contained HTML page: title, preface, the Markdown table as an HTML table, the
/// animation, the plot and the stills as data: URIs, and a script that checks they decoded.
[[nodiscard]] std::string bench_html(const std::string& title, const std::string& preface,
                                     const std::string& markdown, const BenchHtmlMedia& media);

}  // namespace cullkit::cli
