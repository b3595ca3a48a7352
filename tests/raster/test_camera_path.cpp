// Camera paths: interpolation of waypoints, C1 joins, arc-length parameterisation, poses.
#include <cullkit/raster/camera_path.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

namespace {

using cullkit::BezierSpline;
using cullkit::CameraPath;
using cullkit::CameraPathDesc;
using cullkit::CubicBezier;
using cullkit::SplineKind;
using cullkit::SplineOptions;

std::vector<glm::vec3> random_waypoints(std::uint32_t seed, std::size_t n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coord(-50.0f, 50.0f);
  std::vector<glm::vec3> p;
  while (p.size() < n) {
    glm::vec3 q(coord(rng), coord(rng) * 0.2f, coord(rng));
    if (p.empty() || glm::length(q - p.back()) > 5.0f) p.push_back(q);
  }
  return p;
}

float rel_err(const glm::vec3& a, const glm::vec3& b) {
  return glm::length(a - b) / std::max(1.0f, std::max(glm::length(a), glm::length(b)));
}

TEST(DeCasteljau, MatchesBernsteinFormAndEndpoints) {
  const std::vector<glm::vec3> c = {{0, 0, 0}, {1, 2, 0}, {3, 3, 1}, {4, 0, 2}, {6, -1, 0}};
  for (float t : {0.0f, 0.1f, 0.37f, 0.5f, 0.9f, 1.0f}) {
    glm::vec3 expect(0.0f);
    const int n = 4;
    for (int k = 0; k <= n; ++k) {
      const float binom = std::tgamma(n + 1.0f) / (std::tgamma(k + 1.0f) * std::tgamma(n - k + 1.0f));
      expect += binom * std::pow(1.0f - t, static_cast<float>(n - k)) * std::pow(t, static_cast<float>(k)) *
                c[static_cast<std::size_t>(k)];
    }
    EXPECT_LT(rel_err(cullkit::de_casteljau(c, t), expect), 1e-5f) << "t=" << t;
  }
  EXPECT_EQ(cullkit::de_casteljau(c, 0.0f), c.front());
  EXPECT_EQ(cullkit::de_casteljau(c, 1.0f), c.back());
  EXPECT_THROW((void)cullkit::de_casteljau(std::span<const glm::vec3>{}, 0.5f), std::invalid_argument);
}

TEST(CubicBezier, DerivativeMatchesFiniteDifference) {
  CubicBezier b{{glm::vec3(0, 0, 0), glm::vec3(1, 3, 0), glm::vec3(4, -1, 2), glm::vec3(5, 0, 0)}};
  EXPECT_LT(rel_err(b.point(0.5f), cullkit::de_casteljau(b.b, 0.5f)), 1e-6f);
  for (float t : {0.05f, 0.3f, 0.6f, 0.95f}) {
    const float h = 1e-3f;
    const glm::vec3 fd = (b.point(t + h) - b.point(t - h)) / (2 * h);
    EXPECT_LT(rel_err(b.derivative(t), fd), 1e-3f);
  }
  EXPECT_LT(rel_err(b.derivative(0.0f), 3.0f * (b.b[1] - b.b[0])), 1e-6f);
  EXPECT_LT(rel_err(b.derivative(1.0f), 3.0f * (b.b[3] - b.b[2])), 1e-6f);
}

class SplineKinds : public ::testing::TestWithParam<std::tuple<SplineKind, bool>> {};

TEST_P(SplineKinds, PassesThroughWaypointsWithC1Joins) {
  const auto [kind, closed] = GetParam();
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    const auto p = random_waypoints(seed, 3 + seed % 9);
    const BezierSpline s = BezierSpline::through(p, SplineOptions{kind, closed});
    ASSERT_EQ(s.segment_count(), closed ? p.size() : p.size() - 1);
    for (std::size_t i = 0; i < p.size(); ++i) {
      EXPECT_LT(rel_err(s.point(static_cast<float>(i)), p[i]), 1e-6f) << "waypoint " << i;
    }
    if (closed) {
      EXPECT_LT(rel_err(s.point(static_cast<float>(p.size())), p[0]), 1e-6f);
    }
    const auto segs = s.segments();
    for (std::size_t i = 0; i + 1 < segs.size() + (closed ? 1 : 0); ++i) {
      const CubicBezier& left = segs[i];
      const CubicBezier& right = segs[(i + 1) % segs.size()];
      EXPECT_EQ(left.b[3], right.b[0]);
      const glm::vec3 dl = left.derivative(1.0f);
      const glm::vec3 dr = right.derivative(0.0f);
      EXPECT_LT(glm::length(dl - dr), 1e-4f * std::max(1.0f, glm::length(dl))) << "join " << i;
      // The A-frame: the join is the midpoint of the crossbar [b2 left, b1 right].
      EXPECT_LT(rel_err(0.5f * (left.b[2] + right.b[1]), left.b[3]), 1e-5f);
      if (kind == SplineKind::c2_aframe) {
        const glm::vec3 al = 6.0f * (left.b[3] - 2.0f * left.b[2] + left.b[1]);
        const glm::vec3 ar = 6.0f * (right.b[2] - 2.0f * right.b[1] + right.b[0]);
        EXPECT_LT(glm::length(al - ar), 1e-3f * std::max(1.0f, glm::length(al))) << "C2 at join " << i;
      }
    }
    // Finite differences around each join agree from the left and from the right.
    for (std::size_t i = 1; i < segs.size(); ++i) {
      const float u = static_cast<float>(i);
      const float h = 1e-3f;
      // Second-order one-sided differences (the second derivative may jump at a C1 join).
      const glm::vec3 left = (3.0f * s.point(u) - 4.0f * s.point(u - h) + s.point(u - 2 * h)) / (2 * h);
      const glm::vec3 right = (-3.0f * s.point(u) + 4.0f * s.point(u + h) - s.point(u + 2 * h)) / (2 * h);
      EXPECT_LT(glm::length(left - right), 0.01f * std::max(1.0f, glm::length(left))) << "join " << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(All, SplineKinds,
                         ::testing::Combine(::testing::Values(SplineKind::c2_aframe,
                                                              SplineKind::c1_catmull_rom),
                                            ::testing::Bool()));

TEST(BezierSpline, NaturalEndsHaveZeroSecondDerivative) {
  const auto p = random_waypoints(7, 6);
  const BezierSpline s = BezierSpline::through(p, {});
  const CubicBezier& first = s.segments().front();
  const CubicBezier& last = s.segments().back();
  EXPECT_LT(glm::length(first.b[0] - 2.0f * first.b[1] + first.b[2]), 1e-3f);
  EXPECT_LT(glm::length(last.b[3] - 2.0f * last.b[2] + last.b[1]), 1e-3f);
}

TEST(BezierSpline, RejectsBadWaypoints) {
  const std::vector<glm::vec3> one = {{0, 0, 0}};
  EXPECT_THROW((void)BezierSpline::through(one), std::invalid_argument);
  const std::vector<glm::vec3> two = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_NO_THROW((void)BezierSpline::through(two));
  EXPECT_THROW((void)BezierSpline::through(two, SplineOptions{SplineKind::c2_aframe, true}),
               std::invalid_argument);
  const std::vector<glm::vec3> dup = {{0, 0, 0}, {1, 0, 0}, {1, 0, 0}};
  EXPECT_THROW((void)BezierSpline::through(dup), std::invalid_argument);
  const std::vector<glm::vec3> loop_dup = {{0, 0, 0}, {1, 0, 0}, {0, 0, 0}};
  EXPECT_NO_THROW((void)BezierSpline::through(loop_dup));
  EXPECT_THROW((void)BezierSpline::through(loop_dup, SplineOptions{SplineKind::c2_aframe, true}),
               std::invalid_argument);
  const std::vector<glm::vec3> nan = {{0, 0, 0}, {std::nanf(""), 0, 0}};
  EXPECT_THROW((void)BezierSpline::through(nan), std::invalid_argument);
  const std::vector<glm::vec3> inf = {{0, 0, 0}, {INFINITY, 0, 0}};
  EXPECT_THROW((void)BezierSpline::through(inf), std::invalid_argument);
  EXPECT_THROW((void)BezierSpline::from_segments({}), std::invalid_argument);
}

TEST(ArcLength, StraightLineLengthIsExact) {
  const std::vector<glm::vec3> p = {{0, 0, 0}, {10, 0, 0}, {30, 0, 0}};
  const BezierSpline s = BezierSpline::through(p, SplineOptions{SplineKind::c1_catmull_rom, false});
  const cullkit::ArcLength arc(s);
  EXPECT_NEAR(arc.total_length(), 30.0f, 1e-3f);
  for (float d : {0.0f, 5.0f, 12.5f, 29.0f}) {
    EXPECT_NEAR(s.point(arc.parameter_at(s, d)).x, d, 1e-3f);
  }
}

TEST(ArcLength, QuarterCircleLength) {
  // The classic cubic approximation of a quarter circle (k = 0.5523): length pi/2 within 0.1%.
  const float k = 0.5522847f;
  const BezierSpline s = BezierSpline::from_segments(
      {CubicBezier{{glm::vec3(1, 0, 0), glm::vec3(1, k, 0), glm::vec3(k, 1, 0), glm::vec3(0, 1, 0)}}});
  const cullkit::ArcLength arc(s);
  EXPECT_NEAR(arc.total_length(), 1.5707963f, 1.5e-3f);
}

// Length of the curve between parameters a and b measured as a fine polyline of spline points:
// independent of the arc-length table and its quadrature.
float polyline_length(const BezierSpline& s, float a, float b, int pieces) {
  float len = 0.0f;
  glm::vec3 prev = s.point(a);
  for (int i = 1; i <= pieces; ++i) {
    const glm::vec3 cur = s.point(a + (b - a) * static_cast<float>(i) / static_cast<float>(pieces));
    len += glm::length(cur - prev);
    prev = cur;
  }
  return len;
}

TEST(ArcLength, EqualDistanceStepsHaveEqualLength) {
  for (std::uint32_t seed = 1; seed <= 10; ++seed) {
    for (bool closed : {false, true}) {
      CameraPathDesc desc;
      desc.waypoints = random_waypoints(seed * 13, 4 + seed % 5);
      desc.spline.closed = closed;
      desc.look = cullkit::LookMode::tangent;
      const CameraPath path(desc);
      const std::size_t steps = 300;
      const float ds = path.length() / static_cast<float>(steps);
      float prev_u = 0.0f;
      for (std::size_t k = 1; k <= steps; ++k) {
        const float u = path.parameter_at(ds * static_cast<float>(k));
        ASSERT_GE(u, prev_u);
        const float step = polyline_length(path.spline(), prev_u, u, 200);
        EXPECT_NEAR(step, ds, 0.01f * ds) << "seed " << seed << " step " << k;
        prev_u = u;
      }
      EXPECT_NEAR(prev_u, static_cast<float>(path.spline().segment_count()), 1e-5f);
      const cullkit::ArcLength arc(path.spline());
      for (float f : {0.1f, 0.33f, 0.5f, 0.77f, 0.999f}) {
        const float s = f * path.length();
        EXPECT_NEAR(arc.length_at(path.spline(), path.parameter_at(s)), s, 1e-4f * path.length());
      }
    }
  }
}

TEST(ArcLength, CameraMovesAtEvenSpeedAlongSmoothPaths) {
  // An uneven orbit (waypoints at irregular angles and radii) and a walk with uneven spacing:
  // the uniform parameter would speed up and slow down by a factor of several; arc length
  // makes every frame's chord equal within 1%.
  std::vector<glm::vec3> orbit;
  for (float a : {0.0f, 0.7f, 1.9f, 2.6f, 3.9f, 5.0f}) {
    const float r = 40.0f + 10.0f * std::sin(3.0f * a);
    orbit.emplace_back(r * std::cos(a), 12.0f, r * std::sin(a));
  }
  const std::vector<glm::vec3> walk = {
      {0, 1.6f, 0}, {4, 1.6f, 0}, {12, 1.6f, 2}, {17, 1.6f, 9}, {32, 1.6f, 12}};
  for (const auto& [points, closed] : {std::pair{orbit, true}, std::pair{walk, false}}) {
    for (SplineKind kind : {SplineKind::c2_aframe, SplineKind::c1_catmull_rom}) {
      CameraPathDesc desc;
      desc.waypoints = points;
      desc.spline = {kind, closed};
      const CameraPath path(desc);
      const std::size_t frames = 240;
      float lo = INFINITY;
      float hi = 0.0f;
      glm::vec3 prev = path.pose_at_fraction(0.0f).eye;
      for (std::size_t k = 1; k <= frames; ++k) {
        const glm::vec3 cur = path.pose_at_fraction(static_cast<float>(k) / frames).eye;
        lo = std::min(lo, glm::length(cur - prev));
        hi = std::max(hi, glm::length(cur - prev));
        prev = cur;
      }
      EXPECT_LT((hi - lo) / hi, 0.01f) << (closed ? "orbit" : "walk") << " kind " << static_cast<int>(kind)
                                       << " lo " << lo << " hi " << hi;
      // The uniform parameter does not have this property (so the test can fail).
      float ulo = INFINITY;
      float uhi = 0.0f;
      const float n = static_cast<float>(path.spline().segment_count());
      for (std::size_t k = 1; k <= frames; ++k) {
        const float d =
            glm::length(path.spline().point(n * k / frames) - path.spline().point(n * (k - 1) / frames));
        ulo = std::min(ulo, d);
        uhi = std::max(uhi, d);
      }
      EXPECT_GT((uhi - ulo) / uhi, 0.2f) << uhi << " " << ulo;
    }
  }
}

TEST(CameraPath, LookModesAndFrames) {
  CameraPathDesc desc;
  desc.waypoints = {{10, 5, 0}, {0, 5, 10}, {-10, 5, 0}, {0, 5, -10}};
  desc.spline.closed = true;
  desc.look = cullkit::LookMode::target;
  desc.look_target = glm::vec3(0, 0, 0);
  const CameraPath orbit(desc);
  for (std::size_t k = 0; k < 8; ++k) {
    const auto pose = orbit.pose_at_fraction(orbit.frame_fraction(k, 8));
    EXPECT_EQ(pose.target, glm::vec3(0, 0, 0));
    EXPECT_NEAR(pose.eye.y, 5.0f, 1e-3f);
  }
  EXPECT_LT(glm::length(orbit.pose_at_fraction(0.0f).eye - glm::vec3(10, 5, 0)), 1e-3f);
  EXPECT_LT(glm::length(orbit.pose_at_fraction(1.0f).eye - glm::vec3(10, 5, 0)), 1e-3f);
  EXPECT_FLOAT_EQ(orbit.frame_fraction(4, 8), 0.5f);

  desc.look = cullkit::LookMode::tangent;
  desc.spline.closed = false;
  desc.waypoints = {{0, 0, 0}, {10, 0, 0}, {20, 0, 0}};
  const CameraPath walk(desc);
  const auto pose = walk.pose_at_fraction(0.5f);
  EXPECT_GT(glm::normalize(pose.target - pose.eye).x, 0.999f);
  EXPECT_FLOAT_EQ(walk.frame_fraction(9, 10), 1.0f);

  // Looking straight along the up hint still gives a usable (non-parallel) up vector.
  desc.waypoints = {{0, 0, 0}, {0, 10, 0}};
  const CameraPath lift(desc);
  const auto up_pose = lift.pose_at_fraction(0.5f);
  EXPECT_GT(glm::length(glm::cross(glm::normalize(up_pose.target - up_pose.eye), up_pose.up)), 0.5f);

  CameraPathDesc bad = desc;
  bad.fovy_degrees = 0.0f;
  EXPECT_THROW((void)CameraPath(bad), std::invalid_argument);
  bad = desc;
  bad.up = glm::vec3(0.0f);
  EXPECT_THROW((void)CameraPath(bad), std::invalid_argument);
  bad = desc;
  bad.look_target = glm::vec3(std::nanf(""));
  EXPECT_THROW((void)CameraPath(bad), std::invalid_argument);
}

}  // namespace
