#pragma once
// Line plots as PNG for `cullkit bench`: stacked panels sharing the x axis, labelled axes and
// ticks, one colour per series, a legend. Lines use the rasterizer's Bresenham (draw_line_2d),
// text stb_easy_font (canvas.hpp).
#include <cullkit/raster/framebuffer.hpp>

#include <string>
#include <vector>

namespace cullkit::cli {

/// One plotted line: y per x = 0, 1, 2, ...
struct PlotSeries {
  std::string label;      ///< Legend text.
  std::vector<double> y;  ///< Values (NaN = gap).
};

/// One panel: a y-axis label and its series.
struct PlotPanel {
  std::string y_label;             ///< e.g. "cull ms".
  std::vector<PlotSeries> series;  ///< Lines.
};

/// Draws the panels stacked vertically into a width x height image with `x_label` under the
/// last one and `title` on top.
[[nodiscard]] Framebuffer draw_plot(const std::vector<PlotPanel>& panels, const std::string& title,
                                    const std::string& x_label, int width, int height);

}  // namespace cullkit::cli
