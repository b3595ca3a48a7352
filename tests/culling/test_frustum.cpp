// Frustum planes and conservative classification against brute force (sample points tested in
// clip space), and the SIMD batch kernels against the scalar reference.
#include <cullkit/culling/frustum.hpp>
#include <cullkit/culling/frustum_batch.hpp>
#include <cullkit/raster/camera.hpp>
#include <cullkit/scene/cpu_features.hpp>

#include <gtest/gtest.h>
#include <glm/gtc/quaternion.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "test_data.hpp"

namespace cullkit {
namespace {

// Point inside the clip volume, in double (the independent reference).
bool inside_clip(const glm::mat4& m, const glm::vec3& p, DepthConvention depth) {
  glm::dvec4 c = glm::dmat4(m) * glm::dvec4(p, 1.0);
  if (!(c.w > 0.0)) return false;
  const bool xy = -c.w <= c.x && c.x <= c.w && -c.w <= c.y && c.y <= c.w;
  if (depth == DepthConvention::standard) return xy && -c.w <= c.z && c.z <= c.w;
  return xy && 0.0 <= c.z && c.z <= c.w;
}

struct Camera3 {
  glm::mat4 vp;
  DepthConvention depth;
};

Camera3 random_camera(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-10.0f, 10.0f);
  std::uniform_int_distribution<int> kind(0, 3);
  const glm::vec3 eye(u(rng), u(rng), u(rng));
  glm::vec3 target(u(rng), u(rng), u(rng));
  if (glm::length(target - eye) < 0.5f) target = eye + glm::vec3(0, 0, -1);
  const glm::vec3 dir = glm::normalize(target - eye);
  const glm::vec3 up = std::fabs(dir.y) > 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
  const int k = kind(rng);
  const DepthConvention depth = (k & 1) ? DepthConvention::reversed : DepthConvention::standard;
  const float far = k == 3 ? std::numeric_limits<float>::infinity() : 30.0f;
  glm::mat4 proj = k == 2 ? orthographic_matrix(-4, 4, -3, 3, 0.5f, 25.0f, depth)
                          : perspective_matrix(1.0f, 1.33f, 0.1f, far, depth);
  return {proj * look_at_matrix(eye, target, up), depth};
}

TEST(Frustum, PlanesMatchClipVolume) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-20.0f, 20.0f);
  int inside = 0;
  for (int c = 0; c < 50; ++c) {
    const Camera3 cam = random_camera(rng);
    bool ok = false;
    const PlaneSet ps = frustum_from_matrix(cam.vp, cam.depth, &ok);
    ASSERT_TRUE(ok);
    ASSERT_GE(ps.count, 5);
    for (int i = 0; i < 2000; ++i) {
      const glm::vec3 p(u(rng), u(rng), u(rng));
      const bool ref = inside_clip(cam.vp, p, cam.depth);
      // The plane test may only be more generous than the clip test, by at most the slack.
      if (ref) {
        EXPECT_TRUE(contains(ps, p));
        ++inside;
      } else if (contains(ps, p)) {
        float worst = 0.0f;
        for (int k = 0; k < ps.count; ++k) worst = std::min(worst, ps.distance(k, p));
        EXPECT_GE(worst, -2.0f * ps.slack[0] - 1e-4f);
      }
    }
  }
  EXPECT_GT(inside, 100);
}

TEST(Frustum, NonFiniteMatrixIsRejected) {
  glm::mat4 m(1.0f);
  m[2][1] = std::numeric_limits<float>::quiet_NaN();
  bool ok = true;
  const PlaneSet ps = frustum_from_matrix(m, DepthConvention::standard, &ok);
  EXPECT_FALSE(ok);
  EXPECT_EQ(ps.count, 0);
}

TEST(Frustum, InfiniteFarDropsFarPlane) {
  const glm::mat4 vp =
      perspective_matrix(1.0f, 1.0f, 0.1f, std::numeric_limits<float>::infinity(), DepthConvention::reversed);
  const PlaneSet ps = frustum_from_matrix(vp, DepthConvention::reversed);
  EXPECT_EQ(ps.count, 5);
  EXPECT_TRUE(contains(ps, glm::vec3(0, 0, -1e6f)));
  EXPECT_FALSE(contains(ps, glm::vec3(0, 0, -0.05f)));  // in front of the near plane
}

// Brute force: sample points of each volume; `outside` must have no sample in the clip volume,
// `inside` must have every sample in it.
TEST(Frustum, ClassificationIsConservative) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-15.0f, 15.0f), s(0.01f, 4.0f), unit(0.0f, 1.0f);
  int counts[3] = {0, 0, 0};
  for (int c = 0; c < 40; ++c) {
    const Camera3 cam = random_camera(rng);
    const PlaneSet ps = frustum_from_matrix(cam.vp, cam.depth);
    for (int i = 0; i < 300; ++i) {
      const glm::vec3 centre(u(rng), u(rng), u(rng));
      const glm::vec3 half(s(rng), s(rng), s(rng));
      const Aabb box{centre - half, centre + half};
      const Sphere sphere{centre, half.x};
      Obb obb;
      obb.center = centre;
      obb.axes = glm::mat3_cast(
          glm::normalize(glm::quat(unit(rng) - 0.5f, unit(rng) - 0.5f, unit(rng) - 0.5f, unit(rng))));
      obb.half_extents = half;
      std::vector<glm::vec3> box_pts, sphere_pts, obb_pts;
      for (int k = 0; k < 8; ++k) {
        const glm::vec3 sign((k & 1) ? 1.f : -1.f, (k & 2) ? 1.f : -1.f, (k & 4) ? 1.f : -1.f);
        box_pts.push_back(centre + sign * half);
        obb_pts.push_back(centre + obb.axes * (sign * half));
      }
      for (int k = 0; k < 60; ++k) {
        const glm::vec3 t(unit(rng) * 2 - 1, unit(rng) * 2 - 1, unit(rng) * 2 - 1);
        box_pts.push_back(centre + t * half);
        obb_pts.push_back(centre + obb.axes * (t * half));
        glm::vec3 d = t;
        if (glm::length(d) > 1e-3f) d = glm::normalize(d);
        sphere_pts.push_back(centre + d * sphere.radius * (k % 2 ? 1.0f : unit(rng)));
      }
      auto check = [&](Containment k, const std::vector<glm::vec3>& pts) {
        ++counts[static_cast<int>(k)];
        for (const glm::vec3& p : pts) {
          const bool in = inside_clip(cam.vp, p, cam.depth);
          if (k == Containment::outside) {
            ASSERT_FALSE(in) << "outside volume has a visible point";
          }
          if (k == Containment::inside) {
            ASSERT_TRUE(in) << "inside volume has a point outside";
          }
        }
      };
      check(classify(ps, box), box_pts);
      check(classify(ps, sphere), sphere_pts);
      check(classify(ps, obb), obb_pts);
      // Plane masking and coherency never change the answer.
      PlaneMask m = ps.full_mask();
      CoherencyHint hint = static_cast<CoherencyHint>(i % ps.count);
      EXPECT_EQ(classify(ps, box, m, &hint), classify(ps, box));
      EXPECT_LT(hint, ps.count);
    }
  }
  EXPECT_GT(counts[0], 100);
  EXPECT_GT(counts[1], 100);
  EXPECT_GT(counts[2], 100);
}

TEST(Frustum, EmptyVolumesAreOutside) {
  const PlaneSet ps = frustum_from_matrix(perspective_matrix(1.0f, 1.0f, 0.1f, 100.0f));
  EXPECT_EQ(classify(ps, Aabb{}), Containment::outside);
  EXPECT_EQ(classify(ps, Sphere{}), Containment::outside);
  EXPECT_EQ(classify(ps, Obb{}), Containment::outside);
}

TEST(FrustumBatch, SimdMatchesScalar) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-30.0f, 30.0f), s(0.0f, 5.0f);
  const std::size_t n = 10007 / static_cast<std::size_t>(test::sanitizer_divisor());
  std::vector<float> cx(n), cy(n), cz(n), ex(n), ey(n), ez(n), r(n);
  for (std::size_t i = 0; i < n; ++i) {
    cx[i] = u(rng), cy[i] = u(rng), cz[i] = u(rng);
    ex[i] = s(rng), ey[i] = s(rng), ez[i] = s(rng), r[i] = s(rng);
    if (i % 97 == 0) ex[i] = -1.0f, r[i] = -1.0f;                       // empty
    if (i % 101 == 0) ey[i] = std::numeric_limits<float>::quiet_NaN();  // bad input
  }
  const AabbSoaView boxes{cx, cy, cz, ex, ey, ez};
  const SphereSoaView spheres{cx, cy, cz, r};
  std::vector<Containment> ref(n), sse(n), avx(n), aut(n);
  std::vector<std::uint32_t> ids(n);
  for (std::size_t i = 0; i < n; ++i) ids[i] = static_cast<std::uint32_t>((i * 7919) % n);
  int cams = 0;
  for (int c = 0; c < 20; ++c, ++cams) {
    const Camera3 cam = random_camera(rng);
    const PlaneSet ps = frustum_from_matrix(cam.vp, cam.depth);
    classify_aabbs(ps, boxes, ref, SimdLevel::scalar);
    classify_aabbs(ps, boxes, sse, SimdLevel::sse41);
    classify_aabbs(ps, boxes, avx, SimdLevel::avx2);
    classify_aabbs(ps, boxes, aut, SimdLevel::best);
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_EQ(ref[i], sse[i]) << i;
      ASSERT_EQ(ref[i], avx[i]) << i;
      ASSERT_EQ(ref[i], aut[i]) << i;
      // The batch rule equals the per-volume classification.
      if (ex[i] >= 0 && ey[i] >= 0) {
        const Aabb b{glm::vec3(cx[i] - ex[i], cy[i] - ey[i], cz[i] - ez[i]),
                     glm::vec3(cx[i] + ex[i], cy[i] + ey[i], cz[i] + ez[i])};
        const Containment single = classify(ps, b);
        // Centre/extent round-trip can move a boundary case by one rounding step only.
        if (single != ref[i]) {
          ASSERT_EQ(static_cast<int>(std::min(single, ref[i])) + 1,
                    static_cast<int>(std::max(single, ref[i])));
        }
      }
    }
    classify_aabbs_indexed(ps, boxes, ids, sse, SimdLevel::sse41);
    classify_aabbs_indexed(ps, boxes, ids, avx, SimdLevel::avx2);
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_EQ(sse[i], ref[ids[i]]);
      ASSERT_EQ(avx[i], ref[ids[i]]);
    }
    classify_spheres(ps, spheres, ref, SimdLevel::scalar);
    classify_spheres(ps, spheres, sse, SimdLevel::sse41);
    classify_spheres(ps, spheres, avx, SimdLevel::avx2);
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_EQ(ref[i], sse[i]);
      ASSERT_EQ(ref[i], avx[i]);
    }
  }
  if (!cpu_has_avx2()) GTEST_LOG_(INFO) << "AVX2 not available: the avx2 path fell back to SSE";
  EXPECT_EQ(cams, 20);
}

}  // namespace
}  // namespace cullkit
