// AABB construction, merging, Arvo transformation, containment, overlap and distance, each
// checked against brute force on seeded random and degenerate inputs.
#include <cullkit/scene/aabb.hpp>
#include <cullkit/scene/aabb_transform_finite.hpp>
#include <cullkit/scene/obb.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "test_data.hpp"

namespace {

using cullkit::Aabb;

std::vector<glm::vec3> random_points(std::mt19937& rng, int n, float scale, glm::vec3 offset = glm::vec3(0)) {
  std::uniform_real_distribution<float> u(-scale, scale);
  std::vector<glm::vec3> pts(static_cast<std::size_t>(n));
  for (auto& p : pts) p = offset + glm::vec3(u(rng), u(rng), u(rng));
  return pts;
}

// Degenerate sets every bounds test runs: single point, duplicates, coplanar, collinear, huge.
std::vector<std::vector<glm::vec3>> degenerate_sets(std::mt19937& rng) {
  std::vector<std::vector<glm::vec3>> sets;
  sets.push_back({glm::vec3(1.5f, -2.0f, 3.0f)});
  sets.push_back(std::vector<glm::vec3>(17, glm::vec3(-4.0f, 0.25f, 9.0f)));
  std::uniform_real_distribution<float> u(-10.0f, 10.0f);
  std::vector<glm::vec3> coplanar, collinear, huge;
  for (int i = 0; i < 50; ++i) {
    coplanar.emplace_back(u(rng), 3.0f, u(rng));
    const float t = u(rng);
    collinear.emplace_back(1.0f + t, 2.0f - 2.0f * t, 0.5f * t);
    huge.emplace_back(1e7f + u(rng), -1e7f + u(rng), 1e7f + u(rng));
  }
  sets.push_back(coplanar);
  sets.push_back(collinear);
  sets.push_back(huge);
  return sets;
}

Aabb brute_box(const std::vector<glm::vec3>& pts) {
  Aabb b;
  for (int k = 0; k < 3; ++k) {
    b.min[k] = std::numeric_limits<float>::infinity();
    b.max[k] = -std::numeric_limits<float>::infinity();
    for (const auto& p : pts) {
      b.min[k] = std::min(b.min[k], p[k]);
      b.max[k] = std::max(b.max[k], p[k]);
    }
  }
  return b;
}

glm::mat4 random_affine(std::mt19937& rng, bool shear) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  glm::mat4 m(1.0f);
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) m[c][r] = shear ? 2.0f * u(rng) : 0.0f;
  if (!shear) {
    // Rotation (from a random quaternion) times non-uniform scale.
    glm::vec4 q(u(rng), u(rng), u(rng), u(rng));
    q = glm::normalize(q);
    const float x = q.x, y = q.y, z = q.z, w = q.w;
    glm::mat3 r(1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y), 2 * (x * y - w * z),
                1 - 2 * (x * x + z * z), 2 * (y * z + w * x), 2 * (x * z + w * y), 2 * (y * z - w * x),
                1 - 2 * (x * x + y * y));
    const glm::vec3 s(0.2f + 3.0f * std::abs(u(rng)), 0.2f + 3.0f * std::abs(u(rng)),
                      0.2f + 3.0f * std::abs(u(rng)));
    for (int c = 0; c < 3; ++c) m[c] = glm::vec4(r[c] * s[c], 0.0f);
  }
  m[3] = glm::vec4(10.0f * u(rng), 10.0f * u(rng), 10.0f * u(rng), 1.0f);
  return m;
}

TEST(Aabb, FromPointsMatchesBruteForce) {
  std::mt19937 rng(1);
  auto sets = degenerate_sets(rng);
  for (int i = 0; i < 50; ++i) sets.push_back(random_points(rng, 1 + i * 37, 5.0f, glm::vec3(i, -i, 2 * i)));
  for (const auto& pts : sets) {
    const Aabb box = cullkit::aabb_from_points(pts);
    const Aabb ref = brute_box(pts);
    EXPECT_EQ(box.min, ref.min);
    EXPECT_EQ(box.max, ref.max);
    EXPECT_FALSE(box.empty());
    for (const auto& p : pts) ASSERT_TRUE(cullkit::contains(box, p));
  }
}

TEST(Aabb, EmptyAndNonFinite) {
  EXPECT_TRUE(cullkit::aabb_from_points({}).empty());
  EXPECT_EQ(cullkit::Aabb{}.volume(), 0.0f);
  EXPECT_EQ(cullkit::Aabb{}.surface_area(), 0.0f);
  std::vector<glm::vec3> pts = {glm::vec3(0), glm::vec3(1), glm::vec3(std::nanf(""), 0, 0), glm::vec3(2)};
  const Aabb nan_box = cullkit::aabb_from_points(pts);
  EXPECT_TRUE(nan_box.empty());  // Never a plausible finite box.
  EXPECT_TRUE(std::isnan(nan_box.min.x) && std::isnan(nan_box.max.z));
  EXPECT_FALSE(cullkit::contains(nan_box, glm::vec3(1)));
  EXPECT_FALSE(cullkit::overlaps(nan_box, Aabb{glm::vec3(-10), glm::vec3(10)}));
  // Infinite coordinates are representable: the box is exact.
  const float inf = std::numeric_limits<float>::infinity();
  pts = {glm::vec3(0), glm::vec3(inf, 1, 1)};
  const Aabb inf_box = cullkit::aabb_from_points(pts);
  EXPECT_EQ(inf_box.max.x, inf);
  EXPECT_EQ(inf_box.min.x, 0.0f);
  // An empty box transforms to an empty box and contains nothing.
  EXPECT_TRUE(cullkit::transform(Aabb{}, glm::mat4(2.0f)).empty());
  EXPECT_FALSE(cullkit::contains(Aabb{}, glm::vec3(0)));
  EXPECT_EQ(cullkit::distance_squared(Aabb{}, glm::vec3(0)), inf);
}

TEST(Aabb, MergeEnclosesBothAndIsSmallest) {
  std::mt19937 rng(2);
  std::vector<Aabb> boxes;
  for (int i = 0; i < 200; ++i) {
    const auto pts = random_points(rng, 1 + i % 7, 3.0f, glm::vec3(i % 13, i % 5, -(i % 11)));
    boxes.push_back(cullkit::aabb_from_points(pts));
  }
  for (std::size_t i = 0; i + 1 < boxes.size(); ++i) {
    const Aabb m = cullkit::merge(boxes[i], boxes[i + 1]);
    EXPECT_TRUE(cullkit::contains(m, boxes[i]));
    EXPECT_TRUE(cullkit::contains(m, boxes[i + 1]));
    std::vector<glm::vec3> all;
    for (const auto& c : cullkit::corners(boxes[i])) all.push_back(c);
    for (const auto& c : cullkit::corners(boxes[i + 1])) all.push_back(c);
    const Aabb ref = brute_box(all);
    EXPECT_EQ(m.min, ref.min);
    EXPECT_EQ(m.max, ref.max);
    EXPECT_EQ(cullkit::merge(boxes[i], Aabb{}).min, boxes[i].min);  // Empty is the identity.
  }
  const Aabb all = cullkit::merge(boxes);
  for (const auto& b : boxes) EXPECT_TRUE(cullkit::contains(all, b));
  EXPECT_TRUE(cullkit::merge(std::span<const Aabb>{}).empty());
}

TEST(Aabb, ArvoTransformIsTightAndRoundsOutward) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int iter = 0; iter < 2000; ++iter) {
    const auto pts = random_points(rng, 2, 4.0f, glm::vec3(iter % 7) * (iter % 3 == 0 ? 1e4f : 1.0f));
    Aabb box = cullkit::aabb_from_points(pts);
    if (iter % 10 == 0) box.max.y = box.min.y;  // Zero extent.
    const glm::mat4 m = random_affine(rng, iter % 2 == 0);
    const Aabb t = cullkit::transform(box, m);
    Aabb ref;
    for (const auto& c : cullkit::corners(box)) {
      const glm::vec3 exact(glm::dmat4(m) * glm::dvec4(glm::dvec3(c), 1.0));
      const glm::vec3 in_float(m * glm::vec4(c, 1.0f));
      ref.expand(exact);
      // Conservative with no tolerance: the exact image and the float image of every corner.
      EXPECT_TRUE(cullkit::contains(t, exact)) << iter;
      EXPECT_TRUE(cullkit::contains(t, in_float)) << iter;
    }
    // Tight: within 1e-5 relative of the exact box.
    const float scale = 1.0f + glm::length(ref.max) + glm::length(ref.min) + glm::length(glm::vec3(m[3]));
    const float tol = 1e-5f * scale;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(t.min[k], ref.min[k], tol);
      EXPECT_NEAR(t.max[k], ref.max[k], tol);
    }
    // Interior points transformed in float map inside, exactly.
    for (int s = 0; s < 8; ++s) {
      const glm::vec3 p = box.min + (box.max - box.min) * glm::vec3(u(rng), u(rng), u(rng));
      if (!cullkit::contains(box, p)) continue;  // Float rounding of the lerp itself.
      EXPECT_TRUE(cullkit::contains(t, glm::vec3(m * glm::vec4(p, 1.0f)))) << iter;
    }
  }
}

// transform_finite() gives transform()'s box bit for bit and refuses exactly the inputs whose
// box is not finite: a NaN or infinite entry anywhere in the matrix (the last row included), a
// result that overflows float, an empty box.
TEST(Aabb, TransformFiniteMatchesTransformAndRefusesNonFinite) {
  std::mt19937 rng(8);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const auto same_bits = [](const Aabb& a, const Aabb& b) {
    for (int k = 0; k < 3; ++k) {
      if (std::bit_cast<std::uint32_t>(a.min[k]) != std::bit_cast<std::uint32_t>(b.min[k])) return false;
      if (std::bit_cast<std::uint32_t>(a.max[k]) != std::bit_cast<std::uint32_t>(b.max[k])) return false;
    }
    return true;
  };
  for (int iter = 0; iter < 2000; ++iter) {
    const auto pts = random_points(rng, 2, 4.0f, glm::vec3(iter % 5) * (iter % 3 == 0 ? 1e4f : 1.0f));
    Aabb box = cullkit::aabb_from_points(pts);
    if (iter % 10 == 0) box.max.x = box.min.x;  // Zero extent.
    glm::mat4 m = random_affine(rng, iter % 2 == 0);
    Aabb out;
    ASSERT_TRUE(cullkit::transform_finite(box, m, out)) << iter;
    const Aabb ref = cullkit::transform(box, m);
    EXPECT_TRUE(same_bits(out, ref)) << iter;
    // The scalar definition (Arvo's sums, then the outward pad), evaluated here independently.
    for (int i = 0; i < 3; ++i) {
      float lo = m[3][i], hi = m[3][i], mag = std::fabs(m[3][i]);
      for (int j = 0; j < 3; ++j) {
        const float a = m[j][i] * box.min[j], b = m[j][i] * box.max[j];
        lo += a < b ? a : b;
        hi += a < b ? b : a;
        mag += std::max(std::fabs(a), std::fabs(b));
      }
      const volatile float pad = mag * 0x1p-20f;  // volatile: no fused multiply-add
      EXPECT_EQ(ref.min[i], lo - pad) << iter;
      EXPECT_EQ(ref.max[i], hi + pad) << iter;
    }
    // Any one non-finite entry is refused.
    glm::mat4 bad = m;
    bad[iter % 4][(iter / 4) % 4] = iter % 2 == 0 ? nan : -inf;
    EXPECT_FALSE(cullkit::transform_finite(box, bad, out)) << iter;
  }
  Aabb out;
  EXPECT_FALSE(cullkit::transform_finite(Aabb{}, glm::mat4(1.0f), out));
  const Aabb unit{glm::vec3(-1.0f), glm::vec3(1.0f)};
  glm::mat4 big(1.0f);
  big[0][0] = big[1][0] = 3e38f;
  EXPECT_FALSE(cullkit::transform_finite(unit, big, out)) << "x sums to 6e38: overflows float";
  glm::mat4 far(1.0f);
  far[3] = glm::vec4(3.4e38f, 0.0f, 0.0f, 1.0f);
  EXPECT_FALSE(cullkit::transform_finite(Aabb{glm::vec3(0.0f), glm::vec3(1e38f)}, far, out))
      << "the translation plus the reach overflows float";
  EXPECT_TRUE(cullkit::transform_finite(unit, glm::mat4(1e30f), out));
}

TEST(Aabb, OverlapsMatchesIntervalAndSampleBruteForce) {
  std::mt19937 rng(4);
  std::uniform_int_distribution<int> gi(-4, 4);
  int overlapping = 0;
  for (int iter = 0; iter < 20000; ++iter) {
    // Integer corners make touching configurations common and exact.
    Aabb a, b;
    for (int k = 0; k < 3; ++k) {
      int a0 = gi(rng), a1 = gi(rng), b0 = gi(rng), b1 = gi(rng);
      a.min[k] = static_cast<float>(std::min(a0, a1));
      a.max[k] = static_cast<float>(std::max(a0, a1));
      b.min[k] = static_cast<float>(std::min(b0, b1));
      b.max[k] = static_cast<float>(std::max(b0, b1));
    }
    // Brute force: the boxes share a lattice point of the half-integer grid iff they overlap
    // (all corners are integers, so a shared point can be rounded to the half grid).
    bool shared = false;
    for (int x = -8; x <= 8 && !shared; ++x)
      for (int y = -8; y <= 8 && !shared; ++y)
        for (int z = -8; z <= 8 && !shared; ++z) {
          const glm::vec3 p(0.5f * x, 0.5f * y, 0.5f * z);
          shared = cullkit::contains(a, p) && cullkit::contains(b, p);
        }
    ASSERT_EQ(cullkit::overlaps(a, b), shared) << iter;
    ASSERT_EQ(cullkit::overlaps(b, a), shared);
    overlapping += shared;
    const bool b_in_a = cullkit::contains(a, b);
    bool all_in = true;
    for (const auto& c : cullkit::corners(b)) all_in &= cullkit::contains(a, c);
    ASSERT_EQ(b_in_a, all_in);
  }
  EXPECT_GT(overlapping, 1000);
  EXPECT_LT(overlapping, 19000);
}

TEST(Aabb, DistanceSquaredMatchesDenseSampling) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-6.0f, 6.0f);
  for (int iter = 0; iter < 300; ++iter) {
    const auto pts = random_points(rng, 2, 2.0f);
    const Aabb box = cullkit::aabb_from_points(pts);
    const glm::vec3 p(u(rng), u(rng), u(rng));
    const float d2 = cullkit::distance_squared(box, p);
    // Closest point by clamping in double, and a dense grid upper bound.
    const glm::dvec3 q = glm::clamp(glm::dvec3(p), glm::dvec3(box.min), glm::dvec3(box.max));
    const double ref = glm::dot(glm::dvec3(p) - q, glm::dvec3(p) - q);
    EXPECT_NEAR(d2, ref, 1e-4 * (1.0 + ref));
    double grid_best = std::numeric_limits<double>::infinity();
    const int g = 12;
    for (int i = 0; i <= g; ++i)
      for (int j = 0; j <= g; ++j)
        for (int k = 0; k <= g; ++k) {
          const glm::dvec3 s =
              glm::dvec3(box.min) + glm::dvec3(box.max - box.min) * glm::dvec3(i, j, k) / double(g);
          grid_best = std::min(grid_best, glm::dot(glm::dvec3(p) - s, glm::dvec3(p) - s));
        }
    EXPECT_LE(d2, grid_best * (1 + 1e-5) + 1e-6);
    EXPECT_EQ(d2 == 0.0f, cullkit::contains(box, p));
  }
}

TEST(Aabb, VolumeAndArea) {
  const Aabb b{glm::vec3(0, 0, 0), glm::vec3(1, 2, 3)};
  EXPECT_FLOAT_EQ(b.volume(), 6.0f);
  EXPECT_FLOAT_EQ(b.surface_area(), 2.0f * (2 + 6 + 3));
  const Aabb flat{glm::vec3(0), glm::vec3(1, 1, 0)};
  EXPECT_FLOAT_EQ(flat.volume(), 0.0f);
  EXPECT_FLOAT_EQ(flat.surface_area(), 2.0f);
  EXPECT_FALSE(flat.empty());
}

}  // namespace
