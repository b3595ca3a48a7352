// The convex-polygon clipper (clip_polygon.hpp): kept region against brute-force point sampling,
// split parts tiling the input, shared edges cut at the same point, degenerate and coplanar
// input, NaN, the output bound and overflow.
#include <cullkit/scene/clip_polygon.hpp>

#include <gtest/gtest.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>
#include <span>
#include <vector>

namespace {

using cullkit::clip_convex_polygon;
using cullkit::clip_output_bound;
using cullkit::clip_overflow;
using cullkit::CutAlongEdge;
using cullkit::CutFromFront;
using cullkit::HalfSpace;
using cullkit::Slab;
using cullkit::split_convex_polygon;

// A line n.p + c = 0 in the plane; positive side in front.
struct Line {
  glm::vec2 n;
  float c;
  float operator()(const glm::vec2& p) const { return n.x * p.x + n.y * p.y + c; }
};

// Random convex polygon: sorted angles on an ellipse around a random centre (counter-clockwise).
std::vector<glm::vec2> random_convex(std::mt19937& rng, int n) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<float> angles(static_cast<std::size_t>(n));
  for (float& a : angles) a = 2.0f * std::numbers::pi_v<float> * u(rng);
  std::sort(angles.begin(), angles.end());
  const glm::vec2 centre(4.0f * u(rng) - 2.0f, 4.0f * u(rng) - 2.0f);
  const glm::vec2 radii(0.5f + 2.0f * u(rng), 0.5f + 2.0f * u(rng));
  std::vector<glm::vec2> p;
  for (float a : angles) p.push_back(centre + radii * glm::vec2(std::cos(a), std::sin(a)));
  return p;
}

Line random_line(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const float a = std::numbers::pi_v<float> * u(rng);
  return Line{glm::vec2(std::cos(a), std::sin(a)), 2.0f * u(rng)};
}

// Signed distance (double) of q inside the counter-clockwise convex polygon: the minimum over the
// edges of the distance to the edge line, positive inside.
double inside_margin(std::span<const glm::vec2> poly, const glm::dvec2& q) {
  double m = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const glm::dvec2 a(poly[i]), b(poly[(i + 1) % poly.size()]);
    const glm::dvec2 e = b - a;
    const double len = glm::length(e);
    if (len == 0.0) continue;
    m = std::min(m, (e.x * (q.y - a.y) - e.y * (q.x - a.x)) / len);
  }
  return m;
}

double area(std::span<const glm::vec2> poly) {
  double s = 0.0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const glm::dvec2 a(poly[i]), b(poly[(i + 1) % poly.size()]);
    s += a.x * b.y - a.y * b.x;
  }
  return 0.5 * s;
}

bool same_bits(const glm::vec2& a, const glm::vec2& b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

TEST(ClipPolygon, KeptRegionEqualsBruteForceSampling) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  constexpr double tol = 1e-4;  // samples this close to an edge or the line are not judged
  for (int trial = 0; trial < 400; ++trial) {
    const auto poly = random_convex(rng, 3 + trial % 10);
    const Line line = random_line(rng);
    std::vector<glm::vec2> out(clip_output_bound(poly.size()));
    const std::size_t n =
        clip_convex_polygon(std::span<const glm::vec2>(poly), std::span<glm::vec2>(out), line);
    ASSERT_NE(n, clip_overflow);
    ASSERT_LE(n, poly.size() + 1) << "a convex polygon gains at most one vertex";
    out.resize(n);
    EXPECT_GE(area(out), -1e-9) << "orientation kept";
    for (int s = 0; s < 400; ++s) {
      const glm::dvec2 q(u(rng), u(rng));
      const double in_poly = inside_margin(poly, q);
      const double d = double(line.n.x) * q.x + double(line.n.y) * q.y + double(line.c);
      const bool expect_in = in_poly > tol && d > tol;
      const bool expect_out = in_poly < -tol || d < -tol;
      if (!expect_in && !expect_out) continue;
      const bool in_result = n >= 3 && inside_margin(out, q) > 0.0;
      EXPECT_EQ(in_result, expect_in) << "trial " << trial << " sample " << q.x << ", " << q.y;
    }
  }
}

TEST(ClipPolygon, SplitPartsTileThePolygonAndShareTheirCuts) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 400; ++trial) {
    const auto poly = random_convex(rng, 3 + trial % 10);
    const Line line = random_line(rng);
    std::vector<glm::vec2> front(clip_output_bound(poly.size())), back(clip_output_bound(poly.size()));
    std::size_t nf = 0, nb = 0;
    ASSERT_TRUE(split_convex_polygon(std::span<const glm::vec2>(poly), std::span<glm::vec2>(front),
                                     std::span<glm::vec2>(back), nf, nb, line, Slab{0.0f}));
    front.resize(nf);
    back.resize(nb);
    EXPECT_NEAR(area(front) + area(back), area(poly), 1e-5 * std::abs(area(poly)) + 1e-9);
    // Both parts start from the same cut values (bit for bit).
    for (const glm::vec2& p : front) {
      if (std::find(poly.begin(), poly.end(), p) != poly.end()) continue;
      EXPECT_TRUE(std::any_of(back.begin(), back.end(), [&](const glm::vec2& b) { return same_bits(p, b); }));
    }
    // The front part is exactly what the one-sided clip keeps with the same rule.
    std::vector<glm::vec2> clipped(clip_output_bound(poly.size()));
    const std::size_t nc = clip_convex_polygon(std::span<const glm::vec2>(poly),
                                               std::span<glm::vec2>(clipped), line, Slab{0.0f});
    ASSERT_EQ(nc, nf);
    for (std::size_t i = 0; i < nc; ++i) EXPECT_TRUE(same_bits(clipped[i], front[i]));
  }
}

// Two triangles sharing an edge traverse it in opposite directions; CutFromFront gives both the
// same crossing point, so clipped meshes stay watertight.
TEST(ClipPolygon, SharedEdgeIsCutAtTheSamePoint) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  int cuts = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const glm::vec2 p(u(rng), u(rng)), q(u(rng), u(rng)), r(u(rng), u(rng)), s(u(rng), u(rng));
    const Line line = random_line(rng);
    if ((line(p) >= 0.0f) == (line(q) >= 0.0f)) continue;  // the line must cross the shared edge
    const std::array<glm::vec2, 3> t1{p, q, r}, t2{q, p, s};
    std::array<glm::vec2, 6> o1{}, o2{};
    const std::size_t n1 =
        clip_convex_polygon(std::span<const glm::vec2>(t1), std::span<glm::vec2>(o1), line);
    const std::size_t n2 =
        clip_convex_polygon(std::span<const glm::vec2>(t2), std::span<glm::vec2>(o2), line);
    const glm::vec2 expected = CutFromFront{}(p, q, line(p), line(q));
    EXPECT_TRUE(std::any_of(o1.begin(), o1.begin() + static_cast<std::ptrdiff_t>(n1),
                            [&](const glm::vec2& v) { return same_bits(v, expected); }));
    EXPECT_TRUE(std::any_of(o2.begin(), o2.begin() + static_cast<std::ptrdiff_t>(n2),
                            [&](const glm::vec2& v) { return same_bits(v, expected); }));
    ++cuts;
  }
  EXPECT_GT(cuts, 500);
}

TEST(ClipPolygon, CutsInterpolateFromTheChosenEnd) {
  const glm::vec2 a(0.1f, 0.3f), b(1.7f, -0.9f);
  const float da = 0.3f, db = -1.1f;
  const glm::vec2 from_a = a + (b - a) * (da / (da - db));
  const glm::vec2 from_b = b + (a - b) * (db / (db - da));
  EXPECT_TRUE(same_bits(CutFromFront{}(a, b, da, db), from_a));
  EXPECT_TRUE(same_bits(CutFromFront{}(b, a, db, da), from_a)) << "front end first whatever the order";
  EXPECT_TRUE(same_bits(CutAlongEdge{}(a, b, da, db), from_a));
  EXPECT_TRUE(same_bits(CutAlongEdge{}(b, a, db, da), from_b)) << "edge order";
}

// Vertices of K floats (position and attributes) are interpolated component by component.
TEST(ClipPolygon, AttributesAreInterpolatedLinearly) {
  using V = std::array<float, 4>;  // x, y, u = 2x + 1, w = y
  const std::array<V, 3> tri{V{0, 0, 1, 0}, V{4, 0, 9, 0}, V{0, 4, 1, 4}};
  std::array<V, 6> out{};
  const std::size_t n =
      clip_convex_polygon(std::span<const V>(tri), std::span<V>(out), [](const V& v) { return 2.0f - v[0]; });
  ASSERT_EQ(n, 4u);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_LE(out[i][0], 2.0f);
    EXPECT_FLOAT_EQ(out[i][2], 2.0f * out[i][0] + 1.0f);
    EXPECT_FLOAT_EQ(out[i][3], out[i][1]);
  }
}

TEST(ClipPolygon, DegenerateAndCoplanarInput) {
  const std::array<glm::vec2, 4> square{glm::vec2(0, 0), glm::vec2(1, 0), glm::vec2(1, 1), glm::vec2(0, 1)};
  std::array<glm::vec2, 8> out{}, back{};
  auto clip = [&](auto&& poly, auto&& dist, auto side) {
    return clip_convex_polygon(std::span<const glm::vec2>(poly), std::span<glm::vec2>(out), dist, side);
  };
  // Empty input.
  EXPECT_EQ(clip_convex_polygon(std::span<const glm::vec2>(), std::span<glm::vec2>(out), Line{{1, 0}, 0}),
            0u);
  // Entirely in front: an exact copy; entirely behind: nothing.
  ASSERT_EQ(clip(square, Line{{1, 0}, 5}, HalfSpace{}), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_TRUE(same_bits(out[i], square[i]));
  EXPECT_EQ(clip(square, Line{{1, 0}, -5}, HalfSpace{}), 0u);
  // Coplanar (every vertex on the plane, here a polygon squashed onto the line y = 0): kept whole
  // by the clip, and by both parts of a split.
  const std::array<glm::vec2, 3> flat{glm::vec2(0, 0), glm::vec2(1, 0), glm::vec2(2, 0)};
  EXPECT_EQ(clip(flat, Line{{0, 1}, 0}, HalfSpace{}), 3u);
  std::size_t nf = 0, nb = 0;
  ASSERT_TRUE(split_convex_polygon(std::span<const glm::vec2>(flat), std::span<glm::vec2>(out),
                                   std::span<glm::vec2>(back), nf, nb, Line{{0, 1}, 0}, Slab{1e-6f}));
  EXPECT_EQ(nf, 3u);
  EXPECT_EQ(nb, 3u);
  // A square edge lying in the plane x = 1. Kept from the front side, the square stays whole.
  // Kept from the back side, HalfSpace counts the edge's two vertices as front and cuts both
  // edges that leave them at t = 0, repeating each (the documented zero-length edges); Slab keeps
  // them once and cuts nothing.
  EXPECT_EQ(clip(square, Line{{-1, 0}, 1}, HalfSpace{}), 4u);
  ASSERT_EQ(clip(square, Line{{1, 0}, -1}, HalfSpace{}), 4u);
  EXPECT_TRUE(same_bits(out[0], square[1]) && same_bits(out[1], square[1]));
  EXPECT_TRUE(same_bits(out[2], square[2]) && same_bits(out[3], square[2]));
  ASSERT_EQ(clip(square, Line{{1, 0}, -1}, Slab{0.0f}), 2u);
  EXPECT_TRUE(same_bits(out[0], square[1]) && same_bits(out[1], square[2]));
  // A zero-area polygon across the plane: a zero-area result, no crash.
  const std::array<glm::vec2, 3> sliver{glm::vec2(-1, 0), glm::vec2(0, 0), glm::vec2(1, 0)};
  const std::size_t n = clip(sliver, Line{{1, 0}, 0}, HalfSpace{});
  EXPECT_LE(n, 4u);
  EXPECT_EQ(area(std::span<const glm::vec2>(out.data(), n)), 0.0);
}

TEST(ClipPolygon, NanDistancesAreBehindAndNeverOverflow) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::array<glm::vec2, 4> poly{glm::vec2(0, 0), glm::vec2(1, 0), glm::vec2(nan, 1), glm::vec2(0, 1)};
  std::array<glm::vec2, clip_output_bound(4) + 1> out{};
  const glm::vec2 sentinel(1234.0f, 5678.0f);
  out.back() = sentinel;
  const std::size_t n = clip_convex_polygon(std::span<const glm::vec2>(poly),
                                            std::span<glm::vec2>(out.data(), clip_output_bound(4)),
                                            [](const glm::vec2& p) { return p.x + 10.0f; });
  ASSERT_NE(n, clip_overflow);
  EXPECT_LE(n, clip_output_bound(4));
  EXPECT_TRUE(same_bits(out.back(), sentinel));
  // The NaN vertex is dropped; the points cut on its two edges are NaN (callers reject those).
  std::size_t finite = 0, nans = 0;
  for (std::size_t i = 0; i < n; ++i) (std::isnan(out[i].x) ? nans : finite) += 1;
  EXPECT_EQ(finite, 3u);
  EXPECT_EQ(nans, 2u);
}

TEST(ClipPolygon, OverflowIsReportedAndNothingIsWrittenPastTheSpan) {
  const std::array<glm::vec2, 4> square{glm::vec2(0, 0), glm::vec2(1, 0), glm::vec2(1, 1), glm::vec2(0, 1)};
  const Line diagonal{{1, 1}, -0.5f};  // cuts a corner off: 5 vertices kept
  for (std::size_t cap = 0; cap < 5; ++cap) {
    std::array<glm::vec2, 6> out{};
    const glm::vec2 sentinel(-7.0f, -7.0f);
    for (auto& v : out) v = sentinel;
    EXPECT_EQ(clip_convex_polygon(std::span<const glm::vec2>(square), std::span<glm::vec2>(out.data(), cap),
                                  diagonal),
              clip_overflow);
    for (std::size_t i = cap; i < out.size(); ++i) EXPECT_TRUE(same_bits(out[i], sentinel)) << cap;
    std::array<glm::vec2, 6> front{}, back{};
    std::size_t nf = 0, nb = 0;
    EXPECT_FALSE(split_convex_polygon(std::span<const glm::vec2>(square),
                                      std::span<glm::vec2>(front.data(), cap), std::span<glm::vec2>(back), nf,
                                      nb, diagonal, HalfSpace{}));
  }
  std::array<glm::vec2, 5> exact{};
  EXPECT_EQ(clip_convex_polygon(std::span<const glm::vec2>(square), std::span<glm::vec2>(exact), diagonal),
            5u);
}

}  // namespace
