// Keyframe sampling by the rules of the glTF 2.0 specification, appendix C ("Animation Sampler
// Interpolation Modes"), in double: STEP holds, LINEAR lerps (slerps rotations along the shorter
// arc), CUBICSPLINE evaluates the Hermite segment and normalises rotations.
#include <cullkit/scene/animation.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cullkit {

namespace {

/// The keyframe segment containing t: k with times[k] <= t < times[k + 1], and the fraction.
/// t at or past the ends clamps (k = 0, s = 0 or k = n - 1, s = 0).
void locate(std::span<const float> times, double t, std::size_t& k, double& s) noexcept {
  const std::size_t n = times.size();
  if (n == 1 || !(t > static_cast<double>(times.front()))) {  // NaN clamps to the start too
    k = 0;
    s = 0.0;
    return;
  }
  if (t >= static_cast<double>(times.back())) {
    k = n - 1;
    s = 0.0;
    return;
  }
  // First keyframe after t; times are strictly increasing (checked at load).
  const auto it = std::upper_bound(times.begin(), times.end(), t,
                                   [](double v, float key) { return v < static_cast<double>(key); });
  k = static_cast<std::size_t>(it - times.begin()) - 1;
  const double t0 = times[k], t1 = times[k + 1];
  s = (t - t0) / (t1 - t0);
}

/// Value floats of keyframe k (skipping the in-tangent of a cubic-spline keyframe).
const float* value_at(const AnimationSampler& s, std::size_t k) noexcept {
  const std::size_t stride = s.interpolation == Interpolation::cubic_spline ? 3 * s.components : s.components;
  const std::size_t offset = s.interpolation == Interpolation::cubic_spline ? s.components : 0;
  return s.values.data() + k * stride + offset;
}

void normalise(std::span<float> q, const double* v) noexcept {
  const double len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
  if (!(len > 0.0) || !std::isfinite(len)) {  // a degenerate blend: keep the identity
    q[0] = q[1] = q[2] = 0.0f;
    q[3] = 1.0f;
    return;
  }
  for (int c = 0; c < 4; ++c) q[static_cast<std::size_t>(c)] = static_cast<float>(v[c] / len);
}

}  // namespace

void sample(const AnimationSampler& s, double t, bool rotation, std::span<float> out) noexcept {
  const std::uint32_t n = s.components;
  if (s.times.empty() || out.size() < n) return;
  std::size_t k = 0;
  double f = 0.0;
  locate(s.times, t, k, f);
  const float* a = value_at(s, k);
  if (f == 0.0 || s.interpolation == Interpolation::step) {
    std::copy(a, a + n, out.begin());
    return;
  }
  const float* b = value_at(s, k + 1);
  if (s.interpolation == Interpolation::linear) {
    if (rotation && n == 4) {
      // Spherical linear interpolation along the shorter arc (appendix C: the sign of the dot
      // product flips the second quaternion; near-parallel quaternions fall back to lerp).
      double d = 0.0;
      for (std::uint32_t c = 0; c < 4; ++c) d += static_cast<double>(a[c]) * static_cast<double>(b[c]);
      const double sign = d < 0.0 ? -1.0 : 1.0;
      d = std::min(1.0, std::abs(d));
      double wa = 1.0 - f, wb = f;
      if (d < 1.0 - 1e-9) {
        const double angle = std::acos(d);
        const double sa = std::sin(angle);
        wa = std::sin((1.0 - f) * angle) / sa;
        wb = std::sin(f * angle) / sa;
      }
      double q[4];
      for (std::uint32_t c = 0; c < 4; ++c) q[c] = wa * a[c] + sign * wb * b[c];
      normalise(out, q);  // removes the float rounding of the inputs' unit length
      return;
    }
    for (std::uint32_t c = 0; c < n; ++c) {
      out[c] = static_cast<float>((1.0 - f) * a[c] + f * static_cast<double>(b[c]));
    }
    return;
  }
  // Cubic Hermite: p = h00 v_k + h10 dt b_k + h01 v_k+1 + h11 dt a_k+1, with b_k the out-tangent
  // of keyframe k and a_k+1 the in-tangent of keyframe k + 1 (stored before and after values).
  const double dt = static_cast<double>(s.times[k + 1]) - static_cast<double>(s.times[k]);
  const double f2 = f * f, f3 = f2 * f;
  const double h00 = 2 * f3 - 3 * f2 + 1, h10 = f3 - 2 * f2 + f, h01 = -2 * f3 + 3 * f2, h11 = f3 - f2;
  const float* out_tangent = a + n;  // b_k
  const float* in_tangent = b - n;   // a_k+1
  double q[4];
  for (std::uint32_t c = 0; c < n; ++c) {
    const double v = h00 * a[c] + h10 * dt * out_tangent[c] + h01 * b[c] + h11 * dt * in_tangent[c];
    if (rotation && n == 4) {
      q[c] = v;
    } else {
      out[c] = static_cast<float>(v);
    }
  }
  if (rotation && n == 4) normalise(out, q);
}

void sampler_range(const AnimationSampler& s, std::uint32_t c, float& lo, float& hi) noexcept {
  double l = std::numeric_limits<double>::infinity(), h = -l;
  const std::size_t keys = s.times.size();
  for (std::size_t k = 0; k < keys; ++k) {
    const double v = value_at(s, k)[c];
    l = std::min(l, v);
    h = std::max(h, v);
  }
  if (s.interpolation == Interpolation::cubic_spline) {
    // On [0, 1] h00 + h01 = 1 with both in [0, 1], 0 <= h10 <= 4/27 and -4/27 <= h11 <= 0, so a
    // segment stays within its end values widened by 4/27 dt (|b_k| + |a_k+1|).
    for (std::size_t k = 0; k + 1 < keys; ++k) {
      const double dt = static_cast<double>(s.times[k + 1]) - static_cast<double>(s.times[k]);
      const double va = value_at(s, k)[c], vb = value_at(s, k + 1)[c];
      const double slack = 4.0 / 27.0 * dt *
                           (std::abs(static_cast<double>(value_at(s, k)[c + s.components])) +
                            std::abs(static_cast<double>((value_at(s, k + 1) - s.components)[c])));
      l = std::min(l, std::min(va, vb) - slack);
      h = std::max(h, std::max(va, vb) + slack);
    }
  }
  // Round outward so the float range contains the double one.
  lo = std::nextafter(static_cast<float>(l), -std::numeric_limits<float>::infinity());
  hi = std::nextafter(static_cast<float>(h), std::numeric_limits<float>::infinity());
}

}  // namespace cullkit
