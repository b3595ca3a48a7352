// Line plots for `cullkit bench`.
#include "plot.hpp"

#include "canvas.hpp"

#include <cullkit/raster/renderer.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace cullkit::cli {
namespace {

glm::vec4 series_color(std::size_t i) {
  static const glm::vec4 palette[] = {
      {0.12f, 0.47f, 0.71f, 1}, {1.0f, 0.5f, 0.05f, 1},   {0.17f, 0.63f, 0.17f, 1}, {0.84f, 0.15f, 0.16f, 1},
      {0.58f, 0.4f, 0.74f, 1},  {0.55f, 0.34f, 0.29f, 1}, {0.89f, 0.47f, 0.76f, 1}, {0.5f, 0.5f, 0.5f, 1},
      {0.74f, 0.74f, 0.13f, 1}, {0.09f, 0.75f, 0.81f, 1}};
  return palette[i % (sizeof(palette) / sizeof(palette[0]))];
}

std::string tick_text(double v) {
  char buf[32];
  if (v == 0.0) return "0";
  if (std::abs(v) >= 100.0) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
  } else if (std::abs(v) >= 1.0) {
    std::snprintf(buf, sizeof buf, "%.2g", v);
  } else {
    std::snprintf(buf, sizeof buf, "%.3g", v);
  }
  return buf;
}

// A "nice" step (1, 2, 5 x 10^k) giving about `ticks` intervals over `range`.
double nice_step(double range, int ticks) {
  const double raw = range / std::max(1, ticks);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (raw <= m * mag) return m * mag;
  }
  return 10.0 * mag;
}

}  // namespace

Framebuffer draw_plot(const std::vector<PlotPanel>& panels, const std::string& title,
                      const std::string& x_label, int width, int height) {
  Framebuffer fb(width, height, true, false);
  fb.clear_color(glm::vec4(1.0f));
  const glm::vec4 ink(0.1f, 0.1f, 0.1f, 1.0f);
  const glm::vec4 grid(0.88f, 0.88f, 0.88f, 1.0f);
  const int scale = width >= 900 ? 2 : 1;
  const int left = 60 * scale;
  const int right = 14 * scale;
  const int top = 36 * scale;
  const int bottom = 30 * scale;
  draw_text(fb, left, 6 * scale, title, ink, scale);
  const int n = static_cast<int>(std::max<std::size_t>(1, panels.size()));
  const int gap = 26 * scale;
  const int panel_h = std::max(10, (height - top - bottom - (n - 1) * gap) / n);
  std::size_t max_len = 1;
  for (const auto& p : panels) {
    for (const auto& s : p.series) max_len = std::max(max_len, s.y.size());
  }
  const double x_max = static_cast<double>(std::max<std::size_t>(1, max_len - 1));
  for (int pi = 0; pi < n && pi < static_cast<int>(panels.size()); ++pi) {
    const PlotPanel& panel = panels[static_cast<std::size_t>(pi)];
    const int y0 = top + pi * (panel_h + gap);
    const int y1 = y0 + panel_h;
    const int x0 = left;
    const int x1 = width - right;
    double lo = 0.0;
    double hi = 0.0;
    for (const auto& s : panel.series) {
      for (double v : s.y) {
        if (std::isfinite(v)) hi = std::max(hi, v);
        if (std::isfinite(v)) lo = std::min(lo, v);
      }
    }
    if (!(hi > lo)) hi = lo + 1.0;
    const double ystep = nice_step(hi - lo, 4);
    hi = std::ceil(hi / ystep) * ystep;
    auto px = [&](double x) { return x0 + static_cast<int>(std::lround((x / x_max) * (x1 - x0))); };
    auto py = [&](double y) { return y1 - static_cast<int>(std::lround((y - lo) / (hi - lo) * (y1 - y0))); };
    for (double v = lo; v <= hi + 1e-9 * ystep; v += ystep) {
      draw_line_2d(fb, x0, py(v), x1, py(v), grid);
      const std::string t = tick_text(v);
      draw_text(fb, x0 - text_size(t, scale).x - 4 * scale, py(v) - 3 * scale, t, ink, scale);
    }
    const double xstep = nice_step(x_max, 8);
    for (double v = 0.0; v <= x_max + 1e-9; v += xstep) {
      draw_line_2d(fb, px(v), y1, px(v), y1 + 3 * scale, ink);
      const std::string t = tick_text(v);
      draw_text(fb, px(v) - text_size(t, scale).x / 2, y1 + 5 * scale, t, ink, scale);
    }
    draw_line_2d(fb, x0, y0, x0, y1, ink);
    draw_line_2d(fb, x0, y1, x1, y1, ink);
    // y label above the axis (stb_easy_font cannot rotate text).
    draw_text(fb, 4 * scale, y0 - 12 * scale, panel.y_label, ink, scale);
    for (std::size_t si = 0; si < panel.series.size(); ++si) {
      const auto& s = panel.series[si];
      const glm::vec4 c = series_color(si);
      for (std::size_t k = 1; k < s.y.size(); ++k) {
        if (!std::isfinite(s.y[k - 1]) || !std::isfinite(s.y[k])) continue;
        draw_line_2d(fb, px(static_cast<double>(k - 1)), py(s.y[k - 1]), px(static_cast<double>(k)),
                     py(s.y[k]), c);
      }
      if (s.y.size() == 1 && std::isfinite(s.y[0]))
        fill_rect(fb, px(0) - 2, py(s.y[0]) - 2, px(0) + 3, py(s.y[0]) + 3, c);
      // Legend, top-right of the panel.
      const int ly = y0 + 4 * scale + static_cast<int>(si) * 11 * scale;
      const int lx = x1 - 170 * scale;
      fill_rect(fb, lx, ly + 2 * scale, lx + 12 * scale, ly + 5 * scale, c);
      draw_text(fb, lx + 16 * scale, ly, s.label, ink, scale);
    }
  }
  draw_text(fb, left + (width - left - right) / 2 - text_size(x_label, scale).x / 2, height - 12 * scale,
            x_label, ink, scale);
  return fb;
}

}  // namespace cullkit::cli
