#pragma once
// Internal: the double-precision setup arithmetic shared by the occlusion buffer's draws
// (triangles, occlusion_buffer.cpp; convex occluders, occlusion_convex.cpp): homogeneous lines
// and planes of clip-space vertices (Olano and Greer 1997) and their float edge and plane
// functions with the rounding margins folded in (see occlusion_setup.hpp for what the kernels
// evaluate).
#include "occlusion_setup.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

namespace cullkit::detail {

// Unit roundoff of float, and the safety factor on the float evaluation error bounds (a handful
// of roundings per value, each bounded by eps times the magnitudes involved).
inline constexpr double float_eps = 1.0 / 8388608.0;  // 2^-23
inline constexpr double error_factor = 8.0;

// The next float above / below f: for a positive finite f its bits plus / minus one (what
// std::nextafter returns, without its library call on the per-triangle path).
inline float next_float_up(float f) noexcept {
  if (f > 0.0f && f <= std::numeric_limits<float>::max()) {
    return std::bit_cast<float>(std::bit_cast<std::uint32_t>(f) + 1u);
  }
  return std::nextafter(f, std::numeric_limits<float>::infinity());
}
inline float next_float_down(float f) noexcept {
  if (f > 0.0f && f <= std::numeric_limits<float>::max()) {
    return std::bit_cast<float>(std::bit_cast<std::uint32_t>(f) - 1u);
  }
  return std::nextafter(f, 0.0f);
}
// The largest float <= v (v >= 0): a double depth bound rounded to float without moving it.
inline float float_at_most(double v) noexcept {
  const float f = static_cast<float>(v);
  return static_cast<double>(f) > v ? next_float_down(f) : f;
}

// A homogeneous 2D point (clip x, y, w) or line (a, b, c: a x_ndc + b y_ndc + c = 0), double.
struct H3 {
  double x, y, w;
};
inline H3 cross(const H3& p, const H3& q) noexcept {
  return {p.y * q.w - p.w * q.y, p.w * q.x - p.x * q.w, p.x * q.y - p.y * q.x};
}
inline double dot(const H3& l, const H3& p) noexcept {
  return l.x * p.x + l.y * p.y + l.w * p.w;
}
inline double abs_dot(const H3& l, const H3& p) noexcept {
  return std::fabs(l.x * p.x) + std::fabs(l.y * p.y) + std::fabs(l.w * p.w);
}

// An affine function of pixel coordinates f = a px + b py + c (double) with the float margin
// that bounds the kernels' evaluation error; c_in / c_out take the worst / best corner of a
// pixel square, so c_in >= 0 proves the whole square inside, c_out < 0 the whole square outside.
struct EdgeSetup {
  double a, b, c_in, c_out;
};

// The NDC line l = (A, B, C) in pixel coordinates: x_ndc = 2 px / W - 1, y_ndc = 1 - 2 py / H.
struct PixelLine {
  double a, b, c;
};
inline PixelLine to_pixels(const H3& l, double W, double H) noexcept {
  return {l.x * 2.0 / W, -l.y * 2.0 / H, l.w - l.x + l.y};
}

// `slack` (pixels) widens the pixel square by that much on every side (the edge is normalised,
// |a| + |b| = 1): see the coverage slack of draw_triangle.
inline EdgeSetup make_edge(PixelLine e, double extent_x, double extent_y, double slack) noexcept {
  const double s = std::fabs(e.a) + std::fabs(e.b);
  e.a /= s, e.b /= s, e.c /= s;
  const double margin = error_factor * float_eps *
                            (std::fabs(e.a) * extent_x + std::fabs(e.b) * extent_y + std::fabs(e.c) + 2.0) +
                        slack;
  return {e.a, e.b, e.c + std::min(e.a, 0.0) + std::min(e.b, 0.0) - margin,
          e.c + std::max(e.a, 0.0) + std::max(e.b, 0.0) + margin};
}

inline OcclusionEdge to_float(const EdgeSetup& e) noexcept {
  return {static_cast<float>(e.a), static_cast<float>(e.b), static_cast<float>(e.c_in)};
}

// Inverse depth over the plane of triangle (p0, p1, p2) (homogeneous clip vertices, w > 0 where
// it is evaluated): with l_k = p_{k+1} x p_{k+2} and det = det[p0 p1 p2], a screen point p of
// the triangle is the clip point s p with barycentrics s l_k . p / det summing to one, so
// 1/s = (l0 + l1 + l2) . p / det (Olano and Greer, "Triangle scan conversion using 2D
// homogeneous coordinates", 1997). The products of float inputs are exact in double; the error
// bound below covers the remaining roundings, including those of det.
struct PlaneSetup {
  PixelLine f;   // inverse depth = f(px, py)
  double error;  // bound of |computed - exact| of f over the buffer, before float margins
  double det;    // det[p0 p1 p2]
};
// The lines l0 = p1 x p2, l1 = p2 x p0, l2 = p0 x p1 come from the caller, who needs them for the
// triangle's edges too (cross() of those vertices, exactly).
inline bool make_plane(const H3& p0, const H3& p1, const H3& p2, const H3& l0, const H3& l1, const H3& l2,
                       double W, double H, double extent_x, double extent_y, PlaneSetup& out) noexcept {
  const double det = dot(l0, p0);
  // |rounding of det| <= a few eps times the magnitudes of its terms.
  const double det_terms = abs_dot(l0, p0) +
                           std::fabs(p0.x) * (std::fabs(p1.y * p2.w) + std::fabs(p1.w * p2.y)) +
                           std::fabs(p0.y) * (std::fabs(p1.w * p2.x) + std::fabs(p1.x * p2.w)) +
                           std::fabs(p0.w) * (std::fabs(p1.x * p2.y) + std::fabs(p1.y * p2.x));
  const double det_error = 4.0 * std::numeric_limits<double>::epsilon() * det_terms;
  // Degenerate (or too close to it for a bounded relative error): nothing to draw.
  if (!(std::fabs(det) > 1e9 * det_error) || !std::isfinite(det)) return false;
  const H3 sum{l0.x + l1.x + l2.x, l0.y + l1.y + l2.y, l0.w + l1.w + l2.w};
  PixelLine f = to_pixels(sum, W, H);
  f.a /= det, f.b /= det, f.c /= det;
  // Magnitude of the terms that were summed, in pixel space over the buffer, for the rounding
  // bound of the coefficients (cancellation in the sums is then covered).
  const auto terms = [&](const H3& l) {
    const PixelLine t = to_pixels({std::fabs(l.x), std::fabs(l.y), std::fabs(l.w)}, W, H);
    return std::fabs(t.a) * extent_x + std::fabs(t.b) * extent_y + std::fabs(l.w) + std::fabs(l.x) +
           std::fabs(l.y);
  };
  const double magnitude = (terms(l0) + terms(l1) + terms(l2)) / std::fabs(det);
  out.f = f;
  out.error = 16.0 * std::numeric_limits<double>::epsilon() * magnitude;
  out.det = det;
  return std::isfinite(f.a) && std::isfinite(f.b) && std::isfinite(f.c) && std::isfinite(magnitude);
}

// The same plane from one clip vertex p0 and two clip edge vectors e1 = p1 - p0, e2 = p2 - p0
// computed as the matrix's linear part times model-space differences (draw_convex): since
// l0 + l1 + l2 = e1 x e2 and det[p0 p1 p2] = p0 . (e1 x e2), nothing of the size of the distance
// cancels. make_plane()'s conditioning grows with (distance / face size)^2 and refuses the faces
// of a small far solid; here it depends on the viewing angle only. p0_mag, e1_mag, e2_mag bound
// per component the sums of the absolute products each was computed from; the inputs' own
// roundings (a few units in the last place of those sums) are in the error bound.
inline bool make_plane_from_edges(const H3& p0, const H3& e1, const H3& e2, const H3& p0_mag,
                                  const H3& e1_mag, const H3& e2_mag, double W, double H, double extent_x,
                                  double extent_y, PlaneSetup& out) noexcept {
  constexpr double u = std::numeric_limits<double>::epsilon() * 0.5;  // unit roundoff 2^-53
  const H3 n = cross(e1, e2);
  const double det = dot(n, p0);
  // |n - exact| <= 16 u n_mag per component (inputs within 5 u of their magnitudes, products
  // and the difference rounded); |det - exact| <= 32 u p0_mag . n_mag (inputs within 4 u and
  // 16 u, three products and two sums rounded), both with room to spare.
  const H3 n_mag{e1_mag.y * e2_mag.w + e1_mag.w * e2_mag.y, e1_mag.w * e2_mag.x + e1_mag.x * e2_mag.w,
                 e1_mag.x * e2_mag.y + e1_mag.y * e2_mag.x};
  const double det_error = 32.0 * u * (p0_mag.x * n_mag.x + p0_mag.y * n_mag.y + p0_mag.w * n_mag.w);
  // Degenerate (or too close to it for a bounded relative error): as make_plane(), the relative
  // error of det stays below 1e-9 (covered by to_float_plane's relative slack).
  if (!(std::fabs(det) > 1e9 * det_error) || !std::isfinite(det) || !std::isfinite(det_error)) return false;
  // One division: the reciprocal's rounding is one more unit in the last place of f.
  const double inv_det = 1.0 / det;
  PixelLine f = to_pixels(n, W, H);
  f.a *= inv_det, f.b *= inv_det, f.c *= inv_det;
  // Bound of |n . s| over the buffer from n_mag, in pixel space (as make_plane's terms()).
  const PixelLine t = to_pixels(n_mag, W, H);
  const double magnitude =
      (std::fabs(t.a) * extent_x + std::fabs(t.b) * extent_y + n_mag.w + n_mag.x + n_mag.y) *
      std::fabs(inv_det);
  out.f = f;
  // 16 u from n, the rest for to_pixels, the reciprocal and products and the evaluation in
  // double (magnitude itself is within a few u: far inside the factor).
  out.error = 64.0 * u * magnitude;
  out.det = det;
  return std::isfinite(f.a) && std::isfinite(f.b) && std::isfinite(f.c) && std::isfinite(magnitude);
}

// The float lower bound of inverse depth over a pixel square from a plane: worst corner, minus
// the float evaluation margin, the double error and a relative slack of `relative` times the
// largest value it can take (`max_value`), never below `floor` (rounded down to float); over the
// square widened by `slack` pixels on every side.
inline OcclusionPlane to_float_plane(const PlaneSetup& ps, double floor, double max_value, double extent_x,
                                     double extent_y, double slack) noexcept {
  const PixelLine& f = ps.f;
  const double margin = error_factor * float_eps *
                            (std::fabs(f.a) * extent_x + std::fabs(f.b) * extent_y + std::fabs(f.c) +
                             std::fabs(f.a) + std::fabs(f.b)) +
                        ps.error + 1e-9 * max_value + slack * (std::fabs(f.a) + std::fabs(f.b));
  const float floor_f = float_at_most(floor);
  return {static_cast<float>(f.a), static_cast<float>(f.b),
          static_cast<float>(f.c + std::min(f.a, 0.0) + std::min(f.b, 0.0) - margin), floor_f};
}

}  // namespace cullkit::detail
