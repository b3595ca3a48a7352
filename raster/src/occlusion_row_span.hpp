#pragma once
// Row spans of a projected convex shape, shared by the occludee tests on exact footprints
// (occlusion_footprint.cpp: boxes; occlusion_triangles.cpp: triangles).
#include <algorithm>
#include <utility>

namespace cullkit::detail {

// Margin in pixels added on each side of every row span and row band: far above the double
// rounding of projected points (~1e-12 px on a 4096-pixel buffer), so the spans hold every pixel
// the exact projection touches.
inline constexpr double span_slack = 1e-6;

// floor() of v clamped to [lo - 1, hi + 1] (no libm call; v finite).
[[nodiscard]] inline int floor_clamped(double v, int lo, int hi) noexcept {
  const double c = std::clamp(v, static_cast<double>(lo) - 1.0, static_cast<double>(hi) + 1.0);
  const int t = static_cast<int>(c);
  return t - (c < static_cast<double>(t) ? 1 : 0);
}

// Widens [lo, hi] by the x range of the screen segment (ax, ay)-(bx, by) clipped to the band
// b0 <= y <= b1 (nothing when the segment misses the band).
inline void add_segment_in_band(double ax, double ay, double bx, double by, double b0, double b1, double& lo,
                                double& hi) noexcept {
  if (ay > by) std::swap(ax, bx), std::swap(ay, by);
  if (by < b0 || ay > b1) return;
  if (by - ay > 0.0) {
    const double slope = (bx - ax) / (by - ay);
    const double xa = ax + slope * (std::max(ay, b0) - ay), xb = ax + slope * (std::min(by, b1) - ay);
    lo = std::min({lo, xa, xb}), hi = std::max({hi, xa, xb});
  } else {
    lo = std::min({lo, ax, bx}), hi = std::max({hi, ax, bx});
  }
}

}  // namespace cullkit::detail
