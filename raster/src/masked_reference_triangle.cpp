// The double-precision reference of the masked buffer's draws (masked_reference_triangle.hpp).
//
// Screen-homogeneous vertices h_k = ((x + w) W / 2, (w - y) H / 2, w): a screen point (X, Y) is
// the projection of P = sum b_k h_k (clip-space barycentrics b, sum 1) at w_P when
// (X, Y, 1) = P / w_P. With e_0 = h_1 x h_2, e_1 = h_2 x h_0, e_2 = h_0 x h_1 and det = h_0 . e_0,
// E_k(X, Y) = e_k . (X, Y, 1) = b_k det / w_P, so the projection of the triangle's part at w > 0
// is where sign(det) E_k >= 0 for every k, 1 / w_P = (E_0 + E_1 + E_2) / det, and w_P >= near
// adds one more linear constraint, sign(det) (det / near - sum E) >= 0. A pixel square is drawn
// when every constraint holds at its worst corner by a margin above the rounding of every
// coefficient (2^-45 of the magnitudes of its terms, where double rounding is below 2^-50), and
// its depth bound is the plane's smallest value over the covered squares, its numerator lowered
// and its denominator raised by their error bounds, rounded down to float.
#include "masked_reference_triangle.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

namespace cullkit::detail {
namespace {

constexpr double rel = 1.0 / 35184372088832.0;  // 2^-45

// A linear function A X + B Y + C of screen position with the magnitude bound of its rounding.
struct Linear {
  double a{0.0}, b{0.0}, c{0.0};
  double error{0.0};  // bound of |computed - exact| anywhere in [-1, W + 1] x [-1, H + 1]
  [[nodiscard]] double at(double x, double y) const noexcept { return a * x + b * y + c; }
  // The value at the worst corner of the pixel square [x, x + 1] x [y, y + 1], minus the error.
  [[nodiscard]] double worst(double x, double y) const noexcept {
    return (a * (a < 0.0 ? x + 1.0 : x) + b * (b < 0.0 ? y + 1.0 : y) + c) - error;
  }
};

glm::dvec3 cross(const glm::dvec3& u, const glm::dvec3& v) noexcept {
  return {u.y * v.z - u.z * v.y, u.z * v.x - u.x * v.z, u.x * v.y - u.y * v.x};
}

// |u| x |v| componentwise: the magnitudes the cross product's roundings scale with.
glm::dvec3 cross_magnitude(const glm::dvec3& u, const glm::dvec3& v) noexcept {
  const glm::dvec3 a = glm::abs(u), b = glm::abs(v);
  return {a.y * b.z + a.z * b.y, a.z * b.x + a.x * b.z, a.x * b.y + a.y * b.x};
}

float round_down(double value) noexcept {
  if (!(value > 0.0)) return 0.0f;
  float f = static_cast<float>(std::min(value, static_cast<double>(std::numeric_limits<float>::max())));
  if (static_cast<double>(f) > value) f = std::nextafter(f, 0.0f);
  return f;
}

// Rows [first, last] of a height-H screen that can hold a square of the projection of the
// triangle's part at w >= near (h: its screen-homogeneous vertices): the y extent of that part's
// vertices (clipped at w = near), each widened by a row plus 2^-40 of the magnitudes its
// computation rounded (a few double operations, each within 2^-53 of them). Only a speed-up:
// the row solve below decides every square, and a row it would not reach covers less, never more.
void row_range(const glm::dvec3* h, double near, double H, int& first, int& last) noexcept {
  constexpr double tolerance = 1.0 / 1099511627776.0;  // 2^-40
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  // p: a point of the part; magnitude_y and magnitude_z: bounds of the terms its y and z summed.
  const auto add = [&](const glm::dvec3& p, double magnitude_y, double magnitude_z) {
    const double y = p.y / p.z;
    const double slack =
        1.0 + tolerance * ((magnitude_y + std::fabs(y) * magnitude_z) / std::fabs(p.z) + std::fabs(y));
    lo = std::min(lo, y - slack), hi = std::max(hi, y + slack);
  };
  for (int k = 0; k < 3; ++k) {
    const glm::dvec3& p = h[k];
    const glm::dvec3& q = h[(k + 1) % 3];
    if (p.z >= near) add(p, std::fabs(p.y), std::fabs(p.z));
    if ((p.z >= near) != (q.z >= near)) {
      // The edge crosses w = near: its point there, from the end beyond the plane (0 <= t < 1).
      const glm::dvec3& a = p.z >= near ? p : q;
      const glm::dvec3& b = p.z >= near ? q : p;
      const double t = (a.z - near) / (a.z - b.z);
      add(a + t * (b - a), std::fabs(a.y) + std::fabs(b.y), std::fabs(a.z) + std::fabs(b.z));
    }
  }
  first = static_cast<int>(std::clamp(std::floor(lo), 0.0, H));
  last = static_cast<int>(std::clamp(std::floor(hi), -1.0, H - 1.0));
}

}  // namespace

MaskedReferenceOutcome masked_reference_triangle(const glm::vec4* v, const MaskedTiles& tiles, double near,
                                                 std::uint64_t& tiles_touched) noexcept {
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(v[k].x) || !std::isfinite(v[k].y) || !std::isfinite(v[k].z) || !std::isfinite(v[k].w))
      return MaskedReferenceOutcome::non_finite;
  }
  const double W = tiles.width, H = tiles.height;
  glm::dvec3 h[3];
  for (int k = 0; k < 3; ++k) {
    const double x = v[k].x, y = v[k].y, w = v[k].w;
    h[k] = {(x + w) * (0.5 * W), (w - y) * (0.5 * H), w};
  }
  const glm::dvec3 e[3] = {cross(h[1], h[2]), cross(h[2], h[0]), cross(h[0], h[1])};
  const glm::dvec3 m[3] = {cross_magnitude(h[1], h[2]), cross_magnitude(h[2], h[0]),
                           cross_magnitude(h[0], h[1])};
  const double det = glm::dot(h[0], e[0]);
  const double det_error = rel * glm::dot(glm::abs(h[0]), m[0]);
  if (!(std::fabs(det) > det_error)) return MaskedReferenceOutcome::empty;  // edge-on or degenerate
  const double s = det > 0.0 ? 1.0 : -1.0;
  // Error of a function with coefficient magnitudes mag over the screen (|X| <= W + 1, |Y| <= H + 1).
  const auto error_of = [&](const glm::dvec3& mag) {
    return rel * (mag.x * (W + 1.0) + mag.y * (H + 1.0) + mag.z);
  };
  Linear f[4];
  glm::dvec3 sum{0.0}, sum_mag{0.0};
  for (int k = 0; k < 3; ++k) {
    f[k] = {s * e[k].x, s * e[k].y, s * e[k].z, error_of(m[k])};
    sum += e[k], sum_mag += m[k];
  }
  // Beyond the near plane: s (det / near - sum E) >= 0.
  f[3] = {-s * sum.x, -s * sum.y, s * (det / near - sum.z), error_of(sum_mag) + det_error / near};
  // 1 / w = s sum E / |det|: a lower bound from a lowered numerator over a raised denominator.
  const Linear depth{s * sum.x, s * sum.y, s * sum.z, error_of(sum_mag)};
  const double denominator = std::fabs(det) + det_error;
  if (!std::isfinite(denominator) || !std::isfinite(depth.error) || !std::isfinite(f[3].c))
    return MaskedReferenceOutcome::empty;

  // Row spans: the squares whose worst corner passes every constraint, found by solving each for
  // x and then checked at both ends (every constraint is affine in x, so ends passing means the
  // whole span passes; a failing end moves inward).
  const auto passes = [&](int x, int y) {
    for (const Linear& g : f) {
      if (!(g.worst(x, y) >= 0.0)) return false;
    }
    return true;
  };
  constexpr int TH = masked_tile_height, TW = masked_tile_width;
  bool drawn = false;
  int row_first = 0, row_last = -1;
  row_range(h, near, H, row_first, row_last);
  for (int ty = row_first / TH; ty <= row_last / TH && row_first <= row_last; ++ty) {
    int first[TH], last[TH];
    int lo = tiles.width, hi = -1;
    for (int r = 0; r < TH; ++r) {
      first[r] = 0, last[r] = -1;
      const int y = ty * TH + r;
      if (y >= tiles.height) continue;
      double x0 = 0.0, x1 = W - 1.0;
      bool open = true;
      for (const Linear& g : f) {
        // g at the square's worst corner: a (x + [a < 0]) + rest >= 0.
        const double rest = g.b * (g.b < 0.0 ? y + 1.0 : y) + g.c - g.error + (g.a < 0.0 ? g.a : 0.0);
        if (g.a > 0.0) {
          x0 = std::max(x0, std::ceil(std::clamp(-rest / g.a, -2.0, W + 2.0)));
        } else if (g.a < 0.0) {
          x1 = std::min(x1, std::floor(std::clamp(-rest / g.a, -2.0, W + 2.0)));
        } else if (!(rest >= 0.0)) {
          open = false;
        }
      }
      if (!open || !(x0 <= x1)) continue;
      int a = static_cast<int>(x0), b = static_cast<int>(x1);
      for (int step = 0; step < 4 && a <= b && !passes(a, y); ++step) ++a;
      for (int step = 0; step < 4 && a <= b && !passes(b, y); ++step) --b;
      if (a > b || !passes(a, y) || !passes(b, y)) continue;
      first[r] = a, last[r] = b;
      lo = std::min(lo, a), hi = std::max(hi, b);
    }
    for (int tx = std::max(lo, 0) / TW; tx <= hi / TW && hi >= 0; ++tx) {
      const int x_lo = tx * TW, x_hi = x_lo + TW - 1;
      std::uint32_t cover[TH];
      double zmin = std::numeric_limits<double>::infinity();
      for (int r = 0; r < TH; ++r) {
        cover[r] = masked_span_bits(first[r], last[r], x_lo);
        if (cover[r] == 0u) continue;
        const int a = std::max(first[r], x_lo), b = std::min(last[r], x_hi);
        const double y = ty * TH + r;
        // The plane's smallest value over the squares a..b of this row is at a corner.
        const double x = depth.a >= 0.0 ? a : b + 1.0;
        zmin = std::min(zmin, depth.at(x, depth.b >= 0.0 ? y : y + 1.0) - depth.error);
      }
      if (zmin == std::numeric_limits<double>::infinity()) continue;
      drawn = true;
      const float zt = round_down(zmin / denominator);
      const std::size_t t = static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles.tiles_x) +
                            static_cast<std::size_t>(tx);
      if (zt > 0.0f && masked_update_tile(tiles, t, tx, ty, MaskRows::load(cover), zt)) ++tiles_touched;
    }
  }
  return drawn ? MaskedReferenceOutcome::drawn : MaskedReferenceOutcome::empty;
}

}  // namespace cullkit::detail
