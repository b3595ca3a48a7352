// Oriented boxes: tight construction against a brute-force orientation search, merging, exact
// transformation, containment, SAT overlap against an independent corner-projection reference.
#include <cullkit/scene/obb.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "test_data.hpp"

namespace {

using cullkit::Obb;

glm::mat3 random_rotation(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const glm::vec4 q = glm::normalize(glm::vec4(u(rng), u(rng), u(rng), u(rng)));
  const float x = q.x, y = q.y, z = q.z, w = q.w;
  return glm::mat3(1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y), 2 * (x * y - w * z),
                   1 - 2 * (x * x + z * z), 2 * (y * z + w * x), 2 * (x * z + w * y), 2 * (y * z - w * x),
                   1 - 2 * (x * x + y * y));
}

double volume_for_axes(const std::vector<glm::dvec3>& p, const glm::dvec3& a, const glm::dvec3& b,
                       const glm::dvec3& c) {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (const auto& q : p) {
    const double t[3] = {glm::dot(q, a), glm::dot(q, b), glm::dot(q, c)};
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], t[k]), hi[k] = std::max(hi[k], t[k]);
  }
  return (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
}

// Brute-force minimum-volume box: every frame (u, v(theta), w(theta)) for u on a fine Fibonacci
// hemisphere and theta on a 1-degree grid, then a finer grid around the best frames. No hulls,
// no calipers: only projections of all points.
double brute_min_volume(const std::vector<glm::vec3>& pts, int n_dirs) {
  std::vector<glm::dvec3> p(pts.begin(), pts.end());
  const double golden = 3.14159265358979 * (3.0 - std::sqrt(5.0));
  struct Cand {
    double vol;
    glm::dvec3 u;
    double theta;
  };
  auto frame_volume = [&](glm::dvec3 u, double theta) {
    u = glm::normalize(u);
    const glm::dvec3 t = std::abs(u.x) < 0.6 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    const glm::dvec3 v0 = glm::normalize(t - u * glm::dot(u, t));
    const glm::dvec3 w0 = glm::cross(u, v0);
    const glm::dvec3 v = v0 * std::cos(theta) + w0 * std::sin(theta);
    const glm::dvec3 w = glm::cross(u, v);
    return volume_for_axes(p, u, v, w);
  };
  std::vector<Cand> cands;
  for (int i = 0; i < n_dirs; ++i) {
    const double z = 1.0 - (i + 0.5) / n_dirs;  // Hemisphere z in (0, 1].
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const glm::dvec3 u(r * std::cos(golden * i), r * std::sin(golden * i), z);
    for (int deg = 0; deg < 90; ++deg) {
      const double th = deg * 3.14159265358979 / 180.0;
      cands.push_back({frame_volume(u, th), u, th});
    }
  }
  std::partial_sort(cands.begin(), cands.begin() + 10, cands.end(),
                    [](const Cand& a, const Cand& b) { return a.vol < b.vol; });
  double best = cands[0].vol;
  const double step_u = 2.0 / std::sqrt(double(n_dirs));  // About the direction spacing.
  for (int c = 0; c < 10; ++c) {
    Cand cur = cands[static_cast<std::size_t>(c)];
    // Pattern search around the candidate: perturb u in two tangent directions and theta.
    for (double scale = step_u; scale > 1e-4; scale *= 0.5) {
      bool improved = true;
      while (improved) {
        improved = false;
        const glm::dvec3 t = std::abs(cur.u.x) < 0.6 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
        const glm::dvec3 e1 = glm::normalize(t - cur.u * glm::dot(cur.u, t));
        const glm::dvec3 e2 = glm::cross(cur.u, e1);
        for (int k = 0; k < 6; ++k) {
          Cand next = cur;
          const double s = (k % 2 ? -1.0 : 1.0) * scale;
          if (k < 2)
            next.u = glm::normalize(cur.u + e1 * s);
          else if (k < 4)
            next.u = glm::normalize(cur.u + e2 * s);
          else
            next.theta = cur.theta + s;
          // Keep theta meaningful: the reference frame v0 depends on u only through t.
          next.vol = frame_volume(next.u, next.theta);
          if (next.vol < cur.vol * (1 - 1e-12)) cur = next, improved = true;
        }
      }
    }
    best = std::min(best, cur.vol);
  }
  return best;
}

void expect_valid_obb(const Obb& box, const std::vector<glm::vec3>& pts) {
  ASSERT_FALSE(box.empty());
  for (const auto& p : pts) ASSERT_TRUE(cullkit::contains(box, p));
  const glm::mat3& a = box.axes;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(glm::length(a[i]), 1.0f, 1e-5f);
    for (int j = i + 1; j < 3; ++j) EXPECT_NEAR(glm::dot(a[i], a[j]), 0.0f, 1e-5f);
  }
  EXPECT_NEAR(glm::determinant(a), 1.0f, 1e-4f);  // Right-handed.
}

std::vector<glm::vec3> rotated_box_points(std::mt19937& rng, int n, glm::vec3 half, glm::mat3 rot,
                                          glm::vec3 centre, bool with_corners) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<glm::vec3> pts;
  for (int i = 0; i < n; ++i) {
    glm::vec3 t(u(rng), u(rng), u(rng));
    if (with_corners && i < 8) t = glm::vec3((i & 1) ? 1 : -1, (i & 2) ? 1 : -1, (i & 4) ? 1 : -1);
    pts.push_back(centre + rot * (t * half));
  }
  return pts;
}

std::vector<glm::vec3> ellipsoid_points(std::mt19937& rng, int n, glm::vec3 radii, glm::mat3 rot) {
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::vector<glm::vec3> pts;
  for (int i = 0; i < n; ++i)
    pts.push_back(rot * (glm::normalize(glm::vec3(g(rng), g(rng), g(rng))) * radii));
  return pts;
}

TEST(Obb, RotatedBoxCornersGiveTheBoxItself) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> u(0.1f, 5.0f);
  for (int iter = 0; iter < 60; ++iter) {
    const glm::vec3 half(u(rng), u(rng), u(rng));
    const int n = 8 + iter * 500;  // Direct search and the extremal working set both run.
    const auto pts =
        rotated_box_points(rng, n, half, random_rotation(rng), glm::vec3(u(rng), -u(rng), 3), true);
    const Obb box = cullkit::obb_from_points(pts);
    expect_valid_obb(box, pts);
    const float truth = 8.0f * half.x * half.y * half.z;
    EXPECT_LE(box.volume(), truth * 1.002f) << "n=" << n;
  }
}

TEST(Obb, WithinTenPercentOfBruteForceMinimum) {
  std::mt19937 rng(22);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const int dirs = cullkit::test::sanitizer_divisor() > 1 ? 300 : 700;
  double worst = 0.0;
  double sum = 0.0;
  const int sets = 20 / cullkit::test::sanitizer_divisor() + 4;
  for (int iter = 0; iter < sets; ++iter) {
    const int n = 20 + (iter * 37) % 181;
    std::vector<glm::vec3> pts;
    const glm::mat3 rot = random_rotation(rng);
    switch (iter % 4) {
      case 0:
        pts = rotated_box_points(rng, n, glm::vec3(3, 1.5f, 0.4f), rot, glm::vec3(1, 2, 3), false);
        break;
      case 1:
        pts = ellipsoid_points(rng, n, glm::vec3(4, 2, 1), rot);
        break;
      case 2:
        for (int i = 0; i < n; ++i)
          pts.push_back(rot * glm::vec3(5 * u(rng), 2 * u(rng) * u(rng), u(rng) * u(rng) * u(rng)));
        break;
      default:  // A few clusters.
        for (int i = 0; i < n; ++i) {
          const float c = static_cast<float>(i % 3);
          pts.push_back(rot * glm::vec3(3 * c + 0.5f * u(rng), c * c - 1 + 0.5f * u(rng), 0.3f * u(rng)));
        }
    }
    const Obb box = cullkit::obb_from_points(pts);
    expect_valid_obb(box, pts);
    const double ref = brute_min_volume(pts, dirs);
    const double ratio = box.volume() / ref;
    worst = std::max(worst, ratio);
    sum += ratio;
    EXPECT_LE(ratio, 1.10) << "set " << iter << " n=" << n;
  }
  // The contract is 10% per set; the mean guards the search quality against regressions.
  EXPECT_LE(sum / sets, 1.03);
  std::printf("OBB volume / brute-force minimum, worst: %.4f, mean %.4f\n", worst, sum / sets);
}

TEST(Obb, DegenerateInputs) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<float> u(-10.0f, 10.0f);
  // Single point: zero extents.
  std::vector<glm::vec3> one = {glm::vec3(1, 2, 3)};
  Obb b = cullkit::obb_from_points(one);
  expect_valid_obb(b, one);
  EXPECT_EQ(b.volume(), 0.0f);
  for (int n : {2, 50, 5000}) {
    std::vector<glm::vec3> dup(static_cast<std::size_t>(n), glm::vec3(-4, 5, 6));
    b = cullkit::obb_from_points(dup);
    expect_valid_obb(b, dup);
    EXPECT_LE(glm::length(b.half_extents), 1e-5f);
    // Coplanar: a tilted plane; the box is flat.
    const glm::mat3 rot = random_rotation(rng);
    std::vector<glm::vec3> flat, line, huge;
    for (int i = 0; i < n; ++i) {
      flat.push_back(rot * glm::vec3(u(rng), 0.5f * u(rng), 0.0f));
      line.push_back(rot * glm::vec3(u(rng), 0.0f, 0.0f) + glm::vec3(1, 1, 1));
      huge.push_back(glm::vec3(1e7f, -1e7f, 1e7f) + rot * glm::vec3(u(rng), 0.5f * u(rng), 0.1f * u(rng)));
    }
    b = cullkit::obb_from_points(flat);
    expect_valid_obb(b, flat);
    EXPECT_LE(std::min({b.half_extents.x, b.half_extents.y, b.half_extents.z}), 1e-4f) << n;
    b = cullkit::obb_from_points(line);
    expect_valid_obb(b, line);
    std::vector<float> h = {b.half_extents.x, b.half_extents.y, b.half_extents.z};
    std::sort(h.begin(), h.end());
    EXPECT_LE(h[1], 1e-4f) << n;
    b = cullkit::obb_from_points(huge);
    expect_valid_obb(b, huge);
    // Float spacing at 1e7 is 1; the box is within that of the 20 x 10 x 2 slab.
    EXPECT_LE(b.volume(), (20 + 3) * (10 + 3) * (2 + 3)) << n;
  }
  EXPECT_TRUE(cullkit::obb_from_points({}).empty());
  std::vector<glm::vec3> nan = {glm::vec3(0), glm::vec3(std::nanf(""))};
  EXPECT_TRUE(cullkit::obb_from_points(nan).empty());
  EXPECT_FALSE(cullkit::contains(cullkit::obb_from_points(nan), glm::vec3(0)));
}

Obb random_obb(std::mt19937& rng, float spread) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  Obb b;
  b.center = spread * glm::vec3(u(rng), u(rng), u(rng));
  b.axes = random_rotation(rng);
  b.half_extents = glm::vec3(0.1f) + 2.0f * glm::abs(glm::vec3(u(rng), u(rng), u(rng)));
  return b;
}

TEST(Obb, ContainsMatchesLocalCoordinates) {
  std::mt19937 rng(24);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int iter = 0; iter < 500; ++iter) {
    const Obb b = random_obb(rng, 5.0f);
    for (int s = 0; s < 40; ++s) {
      const glm::vec3 t(u(rng), u(rng), u(rng));
      const float m = std::max({std::abs(t.x), std::abs(t.y), std::abs(t.z)});
      const glm::vec3 p = b.center + b.axes * (t * b.half_extents * 1.2f);
      if (m * 1.2f < 0.999f) {
        EXPECT_TRUE(cullkit::contains(b, p));
      }
      if (m * 1.2f > 1.001f) {
        EXPECT_FALSE(cullkit::contains(b, p));
      }
    }
  }
}

// Independent reference: project all 8 corners of both boxes on each of the 15 axes (built as
// explicit vectors, degenerate cross products skipped) in double; returns the largest gap.
double separation_gap(const Obb& a, const Obb& b) {
  const auto ca = cullkit::corners(a);
  const auto cb = cullkit::corners(b);
  std::vector<glm::dvec3> axes;
  for (int i = 0; i < 3; ++i) axes.emplace_back(a.axes[i]), axes.emplace_back(b.axes[i]);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const glm::dvec3 c = glm::cross(glm::dvec3(a.axes[i]), glm::dvec3(b.axes[j]));
      if (glm::length(c) > 1e-6) axes.push_back(glm::normalize(c));
    }
  double gap = -1e300;
  for (const auto& ax : axes) {
    double alo = 1e300, ahi = -1e300, blo = 1e300, bhi = -1e300;
    for (const auto& c : ca)
      alo = std::min(alo, glm::dot(glm::dvec3(c), ax)), ahi = std::max(ahi, glm::dot(glm::dvec3(c), ax));
    for (const auto& c : cb)
      blo = std::min(blo, glm::dot(glm::dvec3(c), ax)), bhi = std::max(bhi, glm::dot(glm::dvec3(c), ax));
    gap = std::max(gap, std::max(blo - ahi, alo - bhi));
  }
  return gap;
}

TEST(Obb, SeparatingAxisTestMatchesReference) {
  std::mt19937 rng(25);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  int overlapping = 0, separated = 0;
  for (int iter = 0; iter < 50000 / cullkit::test::sanitizer_divisor(); ++iter) {
    const Obb a = random_obb(rng, 3.0f);
    Obb b = random_obb(rng, 3.0f);
    if (iter % 4 == 0) b.axes = a.axes;  // Parallel edges: degenerate cross-product axes.
    if (iter % 8 == 1) b.axes = glm::mat3(a.axes[1], a.axes[2], a.axes[0]);
    const double gap = separation_gap(a, b);
    const bool sat = cullkit::overlaps(a, b);
    ASSERT_EQ(sat, cullkit::overlaps(b, a));
    if (gap > 1e-4) {
      ASSERT_FALSE(sat) << iter;
      ++separated;
    } else if (gap < -1e-4) {
      ASSERT_TRUE(sat) << iter;
      ++overlapping;
    }
    // Sample evidence: a point of a inside b proves overlap.
    for (const auto& c : cullkit::corners(a)) {
      if (cullkit::contains(b, c)) {
        ASSERT_TRUE(sat);
      }
    }
  }
  EXPECT_GT(overlapping, 1000);
  EXPECT_GT(separated, 1000);
  // Face-touching boxes count as overlapping.
  Obb a;
  a.center = glm::vec3(0);
  a.half_extents = glm::vec3(1);
  Obb b = a;
  b.center = glm::vec3(2, 0.5f, 0);
  EXPECT_TRUE(cullkit::overlaps(a, b));
  b.center = glm::vec3(2.01f, 0.5f, 0);
  EXPECT_FALSE(cullkit::overlaps(a, b));
  EXPECT_FALSE(cullkit::overlaps(a, Obb{}));
}

TEST(Obb, TransformEnclosesTransformedCornersAndIsExactWithoutShear) {
  std::mt19937 rng(26);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int iter = 0; iter < 3000; ++iter) {
    const Obb b = random_obb(rng, 5.0f);
    glm::mat3 lin;
    const int kind = iter % 3;
    const glm::vec3 s(0.1f + 2 * std::abs(u(rng)), 0.1f + 2 * std::abs(u(rng)), 0.1f + 2 * std::abs(u(rng)));
    if (kind == 0)
      lin =
          random_rotation(rng) * glm::mat3(glm::vec3(s.x, 0, 0), glm::vec3(0, s.y, 0), glm::vec3(0, 0, s.z));
    if (kind == 1) {  // Scale along the box's own axes, then rotate: no shear relative to the box.
      const glm::mat3 d(glm::vec3(s.x, 0, 0), glm::vec3(0, s.y, 0), glm::vec3(0, 0, s.z));
      lin = random_rotation(rng) * b.axes * d * glm::transpose(b.axes);
    }
    if (kind == 2)
      for (int c = 0; c < 3; ++c) lin[c] = 2.0f * glm::vec3(u(rng), u(rng), u(rng));
    if (iter % 50 == 7) lin[0] = -lin[0];  // Mirror.
    glm::mat4 m(lin);
    m[3] = glm::vec4(10 * u(rng), 10 * u(rng), 10 * u(rng), 1);
    const Obb t = cullkit::transform(b, m);
    ASSERT_FALSE(t.empty());
    EXPECT_NEAR(glm::determinant(t.axes), 1.0f, 1e-4f);
    const auto cs = cullkit::corners(b);
    for (const auto& c : cs) {
      const glm::vec3 q(m * glm::vec4(c, 1));
      const glm::vec3 d = q - t.center;
      const float tol = 2e-5f * (1.0f + glm::length(q));
      for (int k = 0; k < 3; ++k) EXPECT_LE(std::abs(glm::dot(d, t.axes[k])), t.half_extents[k] + tol);
    }
    const double det = std::abs(glm::determinant(glm::dmat3(lin)));
    const double vol_ref = det * b.volume();
    if (kind == 1 && iter % 50 != 7) {  // Exact up to rounding slack.
      EXPECT_NEAR(t.volume(), vol_ref, 1e-3 * vol_ref + 1e-5);
    }
    EXPECT_GE(t.volume(), vol_ref * (1 - 1e-4));  // Never smaller than the image.
  }
}

TEST(Obb, MergeEnclosesBoth) {
  std::mt19937 rng(27);
  for (int iter = 0; iter < 500; ++iter) {
    const Obb a = random_obb(rng, 4.0f);
    const Obb b = random_obb(rng, 4.0f);
    const Obb m = cullkit::merge(a, b);
    for (const Obb* src : {&a, &b})
      for (const auto& c : cullkit::corners(*src)) ASSERT_TRUE(cullkit::contains(m, c));
    // No worse than the AABB of both (a tight fit should usually beat it).
    cullkit::Aabb box;
    for (const Obb* src : {&a, &b})
      for (const auto& c : cullkit::corners(*src)) box.expand(c);
    EXPECT_LE(m.volume(), box.volume() * 1.0001f);
  }
  const Obb a = random_obb(rng, 1.0f);
  EXPECT_EQ(cullkit::merge(a, Obb{}).center, a.center);
  EXPECT_EQ(cullkit::merge(Obb{}, a).center, a.center);
}

TEST(Obb, ToAabbAndFromAabb) {
  std::mt19937 rng(28);
  for (int iter = 0; iter < 1000; ++iter) {
    const Obb b = random_obb(rng, 100.0f);
    const cullkit::Aabb box = cullkit::to_aabb(b);
    cullkit::Aabb ref;
    for (const auto& c : cullkit::corners(b)) {
      ASSERT_TRUE(cullkit::contains(box, c));
      ref.expand(c);
    }
    EXPECT_LE(box.volume(), ref.volume() * 1.001f);
    const Obb back = cullkit::obb_from_aabb(ref);
    for (const auto& c : cullkit::corners(ref)) EXPECT_TRUE(cullkit::contains(back, c));
    EXPECT_NEAR(back.volume(), ref.volume(), 1e-4f * ref.volume());
  }
  EXPECT_TRUE(cullkit::to_aabb(Obb{}).empty());
  EXPECT_TRUE(cullkit::obb_from_aabb(cullkit::Aabb{}).empty());
}

TEST(Obb, AroundAxisHoldsThePointsKeepsTheAxisAndIsThinOnAPatch) {
  std::mt19937 rng(29);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int iter = 0; iter < 500; ++iter) {
    // A gently curved patch of a sphere of radius 5 around `axis`, far from the origin.
    const glm::mat3 r = random_rotation(rng);
    const glm::vec3 axis = r[2], offset = glm::vec3(u(rng), u(rng), u(rng)) * 1e4f;
    std::vector<glm::vec3> pts;
    for (int i = 0; i < 48; ++i) {
      const float a = u(rng) * 0.3f, b = u(rng) * 0.3f;
      pts.push_back(offset + 5.0f * glm::normalize(r * glm::vec3(a, b, 1.0f)));
    }
    const Obb box = cullkit::obb_around_axis(pts, axis * 3.0f);  // any length
    for (const glm::vec3& p : pts) ASSERT_TRUE(cullkit::contains(box, p));
    float along = -1.0f;
    for (int k = 0; k < 3; ++k) {
      if (std::fabs(glm::dot(box.axes[k], axis)) > 0.9999f) along = box.half_extents[k];
    }
    ASSERT_GE(along, 0.0f) << "no axis along the given one";
    EXPECT_LT(along, 0.21f);  // half the patch's sagitta: 5 (1 - 1 / sqrt(1.18)) / 2 = 0.199
    // Never larger than the box on the same axis with the PCA frame around it would be by much:
    // the exact rectangle is at most the area of any other rectangle around that axis.
    const Obb full = cullkit::obb_from_points(pts);
    EXPECT_LE(box.volume(), full.volume() * 1.5f + 1e-3f);
  }
  // A zero axis falls back (still holds the points); NaN gives the NaN box; empty, empty.
  const std::vector<glm::vec3> pts = {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}, {0, 0, 3}};
  const Obb fallback = cullkit::obb_around_axis(pts, glm::vec3(0.0f));
  for (const glm::vec3& p : pts) EXPECT_TRUE(cullkit::contains(fallback, p));
  std::vector<glm::vec3> bad = pts;
  bad[1].y = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(cullkit::obb_around_axis(bad, glm::vec3(0, 0, 1)).empty());
  EXPECT_TRUE(cullkit::obb_around_axis({}, glm::vec3(0, 0, 1)).empty());
}

}  // namespace
