// Bézier camera paths: de Casteljau evaluation, A-frame / Catmull-Rom splines, arc length.
#include <cullkit/raster/camera_path.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace cullkit {
namespace {

bool finite(const glm::vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// 5-point Gauss-Legendre nodes and weights on [-1, 1]: exact for polynomials of degree 9, and
// |B'(t)| of a cubic is smooth, so a table interval of 1/32 segment is integrated to ~1e-9.
constexpr double gl_nodes[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                                0.9061798459386640};
constexpr double gl_weights[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                                  0.4786286704993665, 0.2369268850561891};

// Integral of |B'(u)| over [a, b] with a and b inside the same segment (or on its ends).
double integrate_speed(const BezierSpline& spline, double a, double b) {
  if (b <= a) return 0.0;
  const double half = 0.5 * (b - a);
  const double mid = 0.5 * (a + b);
  // Evaluate on the segment of the interval's midpoint so an interval ending at a join does not
  // read the next segment's derivative.
  const auto segs = spline.segments();
  const std::size_t seg = std::min(static_cast<std::size_t>(mid), segs.size() - 1);
  double sum = 0.0;
  for (int k = 0; k < 5; ++k) {
    const double u = mid + half * gl_nodes[k];
    const auto t = static_cast<float>(u - static_cast<double>(seg));
    sum += gl_weights[k] * static_cast<double>(glm::length(segs[seg].derivative(t)));
  }
  return sum * half;
}

void validate_waypoints(std::span<const glm::vec3> p, bool closed) {
  const std::size_t need = closed ? 3 : 2;
  if (p.size() < need) {
    throw std::invalid_argument("camera path: need at least " + std::to_string(need) + " waypoints" +
                                (closed ? " for a closed path" : "") + ", got " + std::to_string(p.size()));
  }
  glm::vec3 lo(std::numeric_limits<float>::infinity());
  glm::vec3 hi(-std::numeric_limits<float>::infinity());
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!finite(p[i]))
      throw std::invalid_argument("camera path: waypoint " + std::to_string(i) + " is not finite");
    lo = glm::min(lo, p[i]);
    hi = glm::max(hi, p[i]);
  }
  const float extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z, 1e-30f});
  const float min_gap = 1e-6f * extent;
  const std::size_t pairs = closed ? p.size() : p.size() - 1;
  for (std::size_t i = 0; i < pairs; ++i) {
    const std::size_t j = (i + 1) % p.size();
    if (glm::length(p[j] - p[i]) <= min_gap) {
      throw std::invalid_argument("camera path: waypoints " + std::to_string(i) + " and " +
                                  std::to_string(j) + " coincide (a segment needs a positive length)");
    }
  }
}

using dvec3 = glm::dvec3;

// De Boor points of the interpolating C2 spline (see the header's contract).
std::vector<dvec3> de_boor_points(std::span<const glm::vec3> p, bool closed) {
  const std::size_t n = p.size();
  std::vector<dvec3> d(n);
  if (!closed) {
    // Natural ends: d_0 = P_0, d_(n-1) = P_(n-1); Thomas algorithm for the inner ones,
    // rows d_(i-1) + 4 d_i + d_(i+1) = 6 P_i (diagonally dominant, no pivoting needed).
    d[0] = dvec3(p[0]);
    d[n - 1] = dvec3(p[n - 1]);
    if (n <= 2) return d;
    const std::size_t m = n - 2;  // unknowns d_1 .. d_(n-2)
    std::vector<double> c(m);
    std::vector<dvec3> r(m);
    for (std::size_t k = 0; k < m; ++k) {
      r[k] = 6.0 * dvec3(p[k + 1]);
      if (k == 0) r[k] -= d[0];
      if (k == m - 1) r[k] -= d[n - 1];
    }
    c[0] = 1.0 / 4.0;
    r[0] /= 4.0;
    for (std::size_t k = 1; k < m; ++k) {
      const double denom = 4.0 - c[k - 1];
      c[k] = 1.0 / denom;
      r[k] = (r[k] - r[k - 1]) / denom;
    }
    for (std::size_t k = m - 1; k-- > 0;) r[k] -= c[k] * r[k + 1];
    for (std::size_t k = 0; k < m; ++k) d[k + 1] = r[k];
    return d;
  }
  // Cyclic system: Gauss-Seidel converges with factor <= 1/2 per sweep (off-diagonal sum 2 vs
  // diagonal 4), so 80 sweeps reach double precision for any n.
  for (std::size_t i = 0; i < n; ++i) d[i] = dvec3(p[i]);
  for (int sweep = 0; sweep < 80; ++sweep) {
    for (std::size_t i = 0; i < n; ++i) {
      const dvec3& prev = d[(i + n - 1) % n];
      const dvec3& next = d[(i + 1) % n];
      d[i] = (6.0 * dvec3(p[i]) - prev - next) / 4.0;
    }
  }
  return d;
}

}  // namespace

glm::vec3 de_casteljau(std::span<const glm::vec3> control, float t) {
  if (control.empty() || control.size() > 32) {
    throw std::invalid_argument("de_casteljau: need 1 to 32 control points, got " +
                                std::to_string(control.size()));
  }
  std::array<glm::vec3, 32> work{};
  std::copy(control.begin(), control.end(), work.begin());
  for (std::size_t level = control.size() - 1; level > 0; --level) {
    for (std::size_t i = 0; i < level; ++i) work[i] = glm::mix(work[i], work[i + 1], t);
  }
  return work[0];
}

glm::vec3 CubicBezier::point(float t) const noexcept {
  // de Casteljau for degree 3, unrolled.
  const glm::vec3 a = glm::mix(b[0], b[1], t);
  const glm::vec3 m = glm::mix(b[1], b[2], t);
  const glm::vec3 c = glm::mix(b[2], b[3], t);
  const glm::vec3 ab = glm::mix(a, m, t);
  const glm::vec3 bc = glm::mix(m, c, t);
  return glm::mix(ab, bc, t);
}

glm::vec3 CubicBezier::derivative(float t) const noexcept {
  // B'(t) = 3 * quadratic Bézier of (b1 - b0, b2 - b1, b3 - b2), also by de Casteljau.
  const glm::vec3 d0 = b[1] - b[0];
  const glm::vec3 d1 = b[2] - b[1];
  const glm::vec3 d2 = b[3] - b[2];
  return 3.0f * glm::mix(glm::mix(d0, d1, t), glm::mix(d1, d2, t), t);
}

BezierSpline BezierSpline::through(std::span<const glm::vec3> p, const SplineOptions& options) {
  validate_waypoints(p, options.closed);
  const std::size_t n = p.size();
  const std::size_t count = options.closed ? n : n - 1;
  std::vector<CubicBezier> segs(count);
  if (options.kind == SplineKind::c2_aframe) {
    const std::vector<dvec3> d = de_boor_points(p, options.closed);
    for (std::size_t i = 0; i < count; ++i) {
      const std::size_t j = (i + 1) % n;
      segs[i].b[0] = p[i];
      segs[i].b[1] = glm::vec3((2.0 * d[i] + d[j]) / 3.0);
      segs[i].b[2] = glm::vec3((d[i] + 2.0 * d[j]) / 3.0);
      segs[i].b[3] = p[j];
    }
  } else {
    std::vector<glm::vec3> tangent(n);
    for (std::size_t i = 0; i < n; ++i) {
      if (options.closed) {
        tangent[i] = 0.5f * (p[(i + 1) % n] - p[(i + n - 1) % n]);
      } else if (i == 0) {
        tangent[i] = p[1] - p[0];
      } else if (i == n - 1) {
        tangent[i] = p[n - 1] - p[n - 2];
      } else {
        tangent[i] = 0.5f * (p[i + 1] - p[i - 1]);
      }
    }
    for (std::size_t i = 0; i < count; ++i) {
      const std::size_t j = (i + 1) % n;
      segs[i].b = {p[i], p[i] + tangent[i] / 3.0f, p[j] - tangent[j] / 3.0f, p[j]};
    }
  }
  return from_segments(std::move(segs));
}

BezierSpline BezierSpline::from_segments(std::vector<CubicBezier> segments) {
  if (segments.empty()) throw std::invalid_argument("bezier spline: no segments");
  for (std::size_t i = 0; i < segments.size(); ++i) {
    for (const glm::vec3& b : segments[i].b) {
      if (!finite(b))
        throw std::invalid_argument("bezier spline: segment " + std::to_string(i) + " is not finite");
    }
  }
  BezierSpline s;
  s.segments_ = std::move(segments);
  return s;
}

glm::vec3 BezierSpline::point(float u) const noexcept {
  const float n = static_cast<float>(segments_.size());
  u = std::clamp(u, 0.0f, n);
  const std::size_t seg = std::min(static_cast<std::size_t>(u), segments_.size() - 1);
  return segments_[seg].point(u - static_cast<float>(seg));
}

glm::vec3 BezierSpline::derivative(float u) const noexcept {
  const float n = static_cast<float>(segments_.size());
  u = std::clamp(u, 0.0f, n);
  const std::size_t seg = std::min(static_cast<std::size_t>(u), segments_.size() - 1);
  return segments_[seg].derivative(u - static_cast<float>(seg));
}

ArcLength::ArcLength(const BezierSpline& spline, std::size_t intervals_per_segment) {
  if (intervals_per_segment == 0 || spline.segment_count() == 0) {
    throw std::invalid_argument("arc length: need at least one segment and one interval per segment");
  }
  const std::size_t n = spline.segment_count() * intervals_per_segment;
  step_ = 1.0f / static_cast<float>(intervals_per_segment);
  cumulative_.resize(n + 1);
  cumulative_[0] = 0.0f;
  double s = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    // Interval ends computed from integers so intervals line up exactly with segment joins.
    const double a = static_cast<double>(k) / static_cast<double>(intervals_per_segment);
    const double b = static_cast<double>(k + 1) / static_cast<double>(intervals_per_segment);
    s += integrate_speed(spline, a, b);
    cumulative_[k + 1] = static_cast<float>(s);
  }
  total_ = static_cast<float>(s);
}

float ArcLength::length_at(const BezierSpline& spline, float u) const noexcept {
  const float n = static_cast<float>(cumulative_.size() - 1);
  const float idx = std::clamp(u / step_, 0.0f, n);
  const auto k = std::min(static_cast<std::size_t>(idx), cumulative_.size() - 2);
  const double a = static_cast<double>(k) * static_cast<double>(step_);
  return cumulative_[k] +
         static_cast<float>(integrate_speed(spline, a, static_cast<double>(std::clamp(u, 0.0f, n * step_))));
}

float ArcLength::parameter_at(const BezierSpline& spline, float s) const noexcept {
  if (!(s > 0.0f)) return 0.0f;  // also NaN
  if (s >= total_) return static_cast<float>(cumulative_.size() - 1) * step_;
  // Last table entry with cumulative <= s.
  const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), s);
  const auto k = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, (it - cumulative_.begin()) - 1));
  const float s0 = cumulative_[k];
  const float s1 = cumulative_[std::min(k + 1, cumulative_.size() - 1)];
  const float u0 = static_cast<float>(k) * step_;
  const float u1 = u0 + step_;
  float u = s1 > s0 ? u0 + (s - s0) / (s1 - s0) * step_ : u0;
  // Newton on f(u) = s(u) - s, kept inside the bracket [u0, u1]; f' = |B'(u)|.
  for (int iter = 0; iter < 3; ++iter) {
    const double f =
        static_cast<double>(cumulative_[k]) + integrate_speed(spline, u0, u) - static_cast<double>(s);
    const float speed = glm::length(spline.derivative(std::min(u, u1 - 1e-7f)));
    if (!(speed > 1e-12f)) break;
    u = std::clamp(u - static_cast<float>(f) / speed, u0, u1);
  }
  return u;
}

namespace {

CameraPathDesc validated(CameraPathDesc desc) {
  validate_waypoints(desc.waypoints, desc.spline.closed);
  if (!finite(desc.look_target)) throw std::invalid_argument("camera path: look target is not finite");
  if (!finite(desc.up) || glm::length(desc.up) < 1e-12f) {
    throw std::invalid_argument("camera path: up vector must be finite and non-zero");
  }
  if (!(desc.fovy_degrees > 0.0f && desc.fovy_degrees < 180.0f)) {
    throw std::invalid_argument("camera path: fovy must be in (0, 180) degrees");
  }
  return desc;
}

}  // namespace

CameraPath::CameraPath(CameraPathDesc desc)
    : desc_(validated(std::move(desc))),
      spline_(BezierSpline::through(desc_.waypoints, desc_.spline)),
      arc_(spline_, 64) {}

CameraPose CameraPath::pose_at_distance(float s) const noexcept {
  const float u = arc_.parameter_at(spline_, s);
  CameraPose pose;
  pose.eye = spline_.point(u);
  pose.up = desc_.up;
  glm::vec3 dir;
  if (desc_.look == LookMode::target) {
    dir = desc_.look_target - pose.eye;
  } else {
    dir = spline_.derivative(u);
    // A cusp (zero derivative) has no direction: look along a nearby chord instead.
    if (glm::length(dir) < 1e-6f) {
      const float n = static_cast<float>(spline_.segment_count());
      dir = spline_.point(std::min(u + 1e-3f, n)) - spline_.point(std::max(u - 1e-3f, 0.0f));
    }
  }
  if (!(glm::length(dir) > 1e-12f)) dir = glm::vec3(0.0f, 0.0f, -1.0f);  // eye on the target
  dir = glm::normalize(dir);
  // An up hint parallel to the view direction makes lookAt degenerate: pick another axis.
  if (glm::length(glm::cross(dir, glm::normalize(pose.up))) < 1e-4f) {
    pose.up = std::abs(dir.y) < 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(0, 0, -1);
  }
  pose.target = pose.eye + dir;
  if (desc_.look == LookMode::target && glm::length(desc_.look_target - pose.eye) > 1e-12f) {
    pose.target = desc_.look_target;
  }
  return pose;
}

CameraPose CameraPath::pose_at_fraction(float f) const noexcept {
  if (!(f >= 0.0f)) f = 0.0f;
  return pose_at_distance(std::min(f, 1.0f) * length());
}

float CameraPath::frame_fraction(std::size_t k, std::size_t n) const noexcept {
  if (n <= 1) return 0.0f;
  const std::size_t denom = desc_.spline.closed ? n : n - 1;
  return static_cast<float>(k) / static_cast<float>(denom);
}

}  // namespace cullkit
