#pragma once
// The outputs of `cullkit bench` from the flights' records: the per-frame CSV, the Markdown
// summary table and the plot (docs/cli.md lists every column).
#include "bench_flight.hpp"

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

}  // namespace cullkit::cli
