// Keyframe sampling against hand-computed values (glTF 2.0 appendix C): LINEAR, STEP and
// CUBICSPLINE, clamping outside the keyframes, slerp along the shorter arc, normalisation after a
// cubic rotation; the weight ranges and morph boxes that bound every allowed combination.
#include <cullkit/scene/animation.hpp>

#include <gtest/gtest.h>

#include <glm/gtc/quaternion.hpp>

#include <array>
#include <cmath>
#include <random>
#include <vector>

namespace cullkit {
namespace {

AnimationSampler make(Interpolation mode, std::vector<float> times, std::vector<float> values,
                      std::uint32_t n) {
  AnimationSampler s;
  s.interpolation = mode;
  s.times = std::move(times);
  s.values = std::move(values);
  s.components = n;
  return s;
}

std::array<float, 4> at(const AnimationSampler& s, double t, bool rotation = false) {
  std::array<float, 4> out{};
  sample(s, t, rotation, out);
  return out;
}

TEST(AnimationSampling, LinearInterpolatesAndClamps) {
  const AnimationSampler s = make(Interpolation::linear, {1, 3}, {0, 0, 0, 2, 4, 6}, 3);
  const auto mid = at(s, 1.5);  // a quarter of the way
  EXPECT_FLOAT_EQ(mid[0], 0.5f);
  EXPECT_FLOAT_EQ(mid[1], 1.0f);
  EXPECT_FLOAT_EQ(mid[2], 1.5f);
  EXPECT_EQ(at(s, 0.0)[2], 0.0f);  // before the first keyframe: the first value
  EXPECT_EQ(at(s, 9.0)[1], 4.0f);  // after the last: the last value
  EXPECT_EQ(at(s, std::nan(""))[0], 0.0f);
}

TEST(AnimationSampling, StepHoldsTheLastKeyframe) {
  const AnimationSampler s = make(Interpolation::step, {0, 1, 2}, {1, 2, 3}, 1);
  EXPECT_EQ(at(s, 0.99)[0], 1.0f);
  EXPECT_EQ(at(s, 1.0)[0], 2.0f);
  EXPECT_EQ(at(s, 1.999)[0], 2.0f);
  EXPECT_EQ(at(s, 2.0)[0], 3.0f);
  EXPECT_EQ(at(s, 50.0)[0], 3.0f);
}

TEST(AnimationSampling, CubicSplineIsTheHermiteSegment) {
  // Keyframe 0: in 0, value 1, out 3; keyframe 1: in -1, value 5, out 0; segment length 2.
  const AnimationSampler s = make(Interpolation::cubic_spline, {0, 2}, {0, 1, 3, -1, 5, 0}, 1);
  // t = 0.5: s = 0.25, h00 = 0.84375, h10 = 0.140625, h01 = 0.15625, h11 = -0.046875:
  // 0.84375 * 1 + 0.140625 * 2 * 3 + 0.15625 * 5 + (-0.046875) * 2 * (-1) = 2.5625.
  EXPECT_FLOAT_EQ(at(s, 0.5)[0], 2.5625f);
  EXPECT_FLOAT_EQ(at(s, 0.0)[0], 1.0f);
  EXPECT_FLOAT_EQ(at(s, 2.0)[0], 5.0f);
  EXPECT_FLOAT_EQ(at(s, 7.0)[0], 5.0f);
}

TEST(AnimationSampling, LinearRotationIsSlerpAlongTheShorterArc) {
  const float h = std::sqrt(0.5f);
  // Identity to 90 degrees about z, the second given with the opposite sign (same rotation).
  const AnimationSampler s = make(Interpolation::linear, {0, 1}, {0, 0, 0, 1, 0, 0, -h, -h}, 4);
  const auto q = at(s, 0.25, true);
  // A quarter of 90 degrees: (0, 0, sin 11.25deg, cos 11.25deg); nlerp would give 20.6 deg / 2.
  EXPECT_NEAR(q[0], 0.0f, 1e-7f);
  EXPECT_NEAR(q[2], 0.19509032f, 1e-6f);
  EXPECT_NEAR(q[3], 0.98078528f, 1e-6f);
  // The same without the rotation rule is a plain lerp of the stored components.
  const auto l = at(s, 0.25, false);
  EXPECT_NEAR(l[2], -0.25f * h, 1e-6f);
}

TEST(AnimationSampling, CubicRotationIsNormalised) {
  // Identity to 180 degrees about z with zero tangents: the Hermite mid-point (0, 0, .5, .5)
  // is not unit; the glTF rule normalises it to 90 degrees about z.
  const AnimationSampler s =
      make(Interpolation::cubic_spline, {0, 1},
           {0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0}, 4);
  const auto q = at(s, 0.5, true);
  EXPECT_NEAR(q[2], std::sqrt(0.5f), 1e-6f);
  EXPECT_NEAR(q[3], std::sqrt(0.5f), 1e-6f);
  EXPECT_NEAR(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1.0f, 1e-6f);
  const auto raw = at(s, 0.5, false);  // not a rotation: the raw Hermite value
  EXPECT_NEAR(raw[2], 0.5f, 1e-6f);
}

TEST(AnimationSampling, SamplerRangeBoundsEveryCubicValue) {
  // Large tangents overshoot both ends of each segment.
  const AnimationSampler s =
      make(Interpolation::cubic_spline, {0, 0.5f, 2}, {0, 0, 8, -6, 1, -9, 4, 0.5f, 0}, 1);
  float lo = 0, hi = 0;
  sampler_range(s, 0, lo, hi);
  float seen_lo = 1e30f, seen_hi = -1e30f;
  for (int i = 0; i <= 4000; ++i) {
    const float v = at(s, 2.0 * i / 4000.0)[0];
    seen_lo = std::min(seen_lo, v);
    seen_hi = std::max(seen_hi, v);
  }
  EXPECT_LE(lo, seen_lo);
  EXPECT_GE(hi, seen_hi);
  EXPECT_GT(seen_hi, 1.0f);  // the spline does leave the keyframe values' range
  // LINEAR: exactly the keyframe range (rounded outward by one float step).
  const AnimationSampler l = make(Interpolation::linear, {0, 1, 2}, {3, -1, 2}, 1);
  sampler_range(l, 0, lo, hi);
  EXPECT_FLOAT_EQ(lo, -1.0f);
  EXPECT_FLOAT_EQ(hi, 3.0f);
  EXPECT_LE(lo, -1.0f);
  EXPECT_GE(hi, 3.0f);
}

TEST(AnimationSampling, MorphVertexBoxIsTheExactEnclosure) {
  const glm::vec3 base(1, 1, 1);
  const std::vector<glm::vec3> deltas{{2, -1, 0}, {-1, 0, 3}};
  const std::vector<float> lo{-0.5f, 0.0f}, hi{1.0f, 2.0f};
  const Aabb box = morph_vertex_box(base, deltas, lo, hi);
  // By hand: x in 1 + [-1, 2] + [-2, 0], y in 1 + [-1, 0.5], z in 1 + [0, 6].
  EXPECT_FLOAT_EQ(box.min.x, -2.0f);
  EXPECT_FLOAT_EQ(box.max.x, 3.0f);
  EXPECT_FLOAT_EQ(box.min.y, 0.0f);
  EXPECT_FLOAT_EQ(box.max.y, 1.5f);
  EXPECT_FLOAT_EQ(box.min.z, 1.0f);
  EXPECT_FLOAT_EQ(box.max.z, 7.0f);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int i = 0; i < 1000; ++i) {
    const float w0 = lo[0] + (hi[0] - lo[0]) * u(rng), w1 = lo[1] + (hi[1] - lo[1]) * u(rng);
    const glm::vec3 p = base + w0 * deltas[0] + w1 * deltas[1];
    EXPECT_TRUE(contains(box, p)) << w0 << " " << w1;
  }
}

}  // namespace
}  // namespace cullkit
