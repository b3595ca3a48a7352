#pragma once
// Camera paths: composite cubic Bézier splines through waypoints, evaluated with de Casteljau and
// re-parameterised by arc length so a camera moving along them travels at even speed.
//
// Math contract (reference notes, section 12):
//  - A cubic segment B(t) = sum_k C(3,k) (1-t)^(3-k) t^k b_k, t in [0,1], is evaluated by repeated
//    linear interpolation (de Casteljau): stable for t in [0,1], exact at t = 0 and t = 1.
//  - Segment i runs from waypoint P_i (t = 0) to P_(i+1) (t = 1); the spline's global parameter is
//    u = i + t, u in [0, segment_count()].
//  - c2_aframe (default): the interpolating C2 cubic spline. De Boor points d_i solve
//    d_(i-1) + 4 d_i + d_(i+1) = 6 P_i (natural ends d_0 = P_0, d_n = P_n; cyclic when closed);
//    each A-frame with apex d_i puts b1 = (2 d_i + d_(i+1)) / 3, b2 = (d_i + 2 d_(i+1)) / 3 and the
//    waypoint P_i at the midpoint of the crossbar [b2 of segment i-1, b1 of segment i], which is
//    exactly the C1 join condition (and also matches second derivatives).
//  - c1_catmull_rom: tangents T_i = (P_(i+1) - P_(i-1)) / 2 (one-sided at open ends),
//    b1 = P_i + T_i / 3, b2 = P_(i+1) - T_(i+1) / 3: C1 only, but never overshoots as far as the C2
//    spline does, which keeps indoor walks away from walls.
//  - Arc length s(u) = integral of |B'(u)| du is tabulated per segment (Gauss-Legendre, 5 points per
//    table interval) and inverted by bracketing plus Newton steps: |s(u(s)) - s| < 1e-5 * length.
#include <glm/glm.hpp>

#include <array>
#include <cstddef>
#include <span>
#include <vector>

namespace cullkit {

/// Point of a Bézier curve of any degree (control.size() - 1, at most 31) at t, by de Casteljau.
/// Throws std::invalid_argument for an empty span or more than 32 control points.
[[nodiscard]] glm::vec3 de_casteljau(std::span<const glm::vec3> control, float t);

/// One cubic Bézier segment with control points b[0..3] (b[0] and b[3] lie on the curve).
struct CubicBezier {
  std::array<glm::vec3, 4> b{};  ///< Control points, world units.

  /// Point at t in [0, 1] (de Casteljau).
  [[nodiscard]] glm::vec3 point(float t) const noexcept;
  /// First derivative dB/dt at t: 3 * (quadratic Bézier of the control point differences).
  [[nodiscard]] glm::vec3 derivative(float t) const noexcept;
};

/// How BezierSpline::through() places the inner control points.
enum class SplineKind {
  c2_aframe,       ///< Interpolating C2 spline via the A-frame construction (de Boor points).
  c1_catmull_rom,  ///< Catmull-Rom tangents: C1, less overshoot.
};

/// Options for BezierSpline::through().
struct SplineOptions {
  SplineKind kind{SplineKind::c2_aframe};  ///< Construction.
  bool closed{false};                      ///< Join the last waypoint back to the first (C1 there too).
};

/// A composite cubic Bézier spline; segment i joins waypoint i to waypoint i + 1.
class BezierSpline {
 public:
  /// Builds the spline through `waypoints` (>= 2, >= 3 when closed; finite; consecutive points
  /// (and last/first when closed) at least 1e-6 * extent apart). Throws std::invalid_argument.
  [[nodiscard]] static BezierSpline through(std::span<const glm::vec3> waypoints,
                                            const SplineOptions& options = {});
  /// Wraps explicit segments (consecutive segments should share end points). Throws
  /// std::invalid_argument when empty or not finite.
  [[nodiscard]] static BezierSpline from_segments(std::vector<CubicBezier> segments);

  /// Number of cubic segments.
  [[nodiscard]] std::size_t segment_count() const noexcept { return segments_.size(); }
  /// The segments.
  [[nodiscard]] std::span<const CubicBezier> segments() const noexcept { return segments_; }
  /// Point at global parameter u in [0, segment_count()] (clamped).
  [[nodiscard]] glm::vec3 point(float u) const noexcept;
  /// dB/du at u (clamped); at a join u = i it is the right-hand derivative (segment i at t = 0).
  [[nodiscard]] glm::vec3 derivative(float u) const noexcept;

 private:
  std::vector<CubicBezier> segments_;
};

/// Arc-length table of a spline: maps distance along the curve to the spline parameter.
class ArcLength {
 public:
  /// Tabulates `spline` with `intervals_per_segment` (>= 1) table intervals per segment.
  explicit ArcLength(const BezierSpline& spline, std::size_t intervals_per_segment = 32);
  /// Total length of the curve, world units.
  [[nodiscard]] float total_length() const noexcept { return total_; }
  /// Global parameter u whose arc length from u = 0 is s (s clamped to [0, total_length()]).
  /// No allocation; bracket by binary search, then Newton steps on s(u) - s.
  [[nodiscard]] float parameter_at(const BezierSpline& spline, float s) const noexcept;
  /// Arc length from u = 0 to u (u clamped); Gauss-Legendre on the partial table interval.
  [[nodiscard]] float length_at(const BezierSpline& spline, float u) const noexcept;

 private:
  float step_{1.0f};               // parameter width of one table interval
  std::vector<float> cumulative_;  // s at u = k * step_, k = 0..N
  float total_{0.0f};
};

/// Where a path camera looks.
enum class LookMode {
  target,   ///< At a fixed world point.
  tangent,  ///< Along the direction of travel.
};

/// A camera pose: eye, a point it looks at, and the up hint (glm::lookAt conventions).
struct CameraPose {
  glm::vec3 eye{0.0f};                  ///< Camera position, world units.
  glm::vec3 target{0.0f, 0.0f, -1.0f};  ///< Point looked at (never equal to eye).
  glm::vec3 up{0.0f, 1.0f, 0.0f};       ///< Up hint (not necessarily orthogonal to the view direction).
};

/// Everything that defines a camera path (what the path JSON file stores).
struct CameraPathDesc {
  std::vector<glm::vec3> waypoints;  ///< Points the eye passes through, in order.
  SplineOptions spline{};            ///< Construction and closure.
  LookMode look{LookMode::target};   ///< Orientation rule.
  glm::vec3 look_target{0.0f};       ///< World point looked at (LookMode::target).
  glm::vec3 up{0.0f, 1.0f, 0.0f};    ///< Up hint.
  float fovy_degrees{60.0f};         ///< Vertical field of view for cameras on this path.
};

/// A camera path ready to sample at even speed.
class CameraPath {
 public:
  /// Builds spline and arc-length table. Throws std::invalid_argument on bad waypoints, a
  /// non-finite target/up, a zero up vector or fovy outside (0, 180).
  explicit CameraPath(CameraPathDesc desc);
  /// The description it was built from.
  [[nodiscard]] const CameraPathDesc& desc() const noexcept { return desc_; }
  /// The spline.
  [[nodiscard]] const BezierSpline& spline() const noexcept { return spline_; }
  /// Length of the path, world units.
  [[nodiscard]] float length() const noexcept { return arc_.total_length(); }
  /// Pose after travelling distance s (clamped to [0, length()]).
  [[nodiscard]] CameraPose pose_at_distance(float s) const noexcept;
  /// Pose at fraction f of the length (f in [0, 1], clamped). Frame k of N (N >= 2) uses
  /// f = k / (N - 1) on open paths and k / N on closed ones (so the loop does not repeat a frame).
  [[nodiscard]] CameraPose pose_at_fraction(float f) const noexcept;
  /// Fraction for frame k of n frames (see pose_at_fraction()).
  [[nodiscard]] float frame_fraction(std::size_t k, std::size_t n) const noexcept;
  /// Spline parameter at distance s (for tests and plots).
  [[nodiscard]] float parameter_at(float s) const noexcept { return arc_.parameter_at(spline_, s); }

 private:
  CameraPathDesc desc_;
  BezierSpline spline_;
  ArcLength arc_;
};

}  // namespace cullkit
