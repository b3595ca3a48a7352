// OcclusionBuffer::parallelepiped_visible(): a box proven hidden is hidden at every point of it
// (dense samples of its surface, projected in double, against the stored depth), it proves at
// least what the rectangle test proves, strictly more for a thin slab seen at an angle, and it
// never hides a box reaching the near plane, on an orthographic frame or with non-finite input.
#include <cullkit/raster/occlusion_buffer.hpp>
#include <cullkit/scene/parallelepiped.hpp>

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include "occlusion_exact.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace cullkit {
namespace {

constexpr int width = 192, height = 128;

// The box's axis-aligned hull.
Aabb hull_of(const Parallelepiped& b) {
  Aabb box;
  for (int i = 0; i < 8; ++i) {
    glm::dvec3 p = b.centre;
    for (int k = 0; k < 3; ++k) p += ((i >> k) & 1) != 0 ? b.half_edges[k] : -b.half_edges[k];
    box.expand(glm::vec3(p));
  }
  // Widen by an ulp-scale amount: the float corners may round inwards.
  const glm::vec3 pad = 1e-5f * (glm::abs(box.min) + glm::abs(box.max)) + glm::vec3(1e-6f);
  return Aabb{box.min - pad, box.max + pad};
}

// Every sample of the box's six faces (a 24 x 24 grid each, edges and corners included) must
// project to a pixel whose stored depth is nearer than the sample: else the box is not hidden.
void expect_hidden_everywhere(const OcclusionBuffer& buf, const glm::mat4& vp, const Parallelepiped& b) {
  const glm::dmat4 m(vp);
  constexpr int n = 24;
  for (int axis = 0; axis < 3; ++axis) {
    for (const double side : {-1.0, 1.0}) {
      for (int i = 0; i <= n; ++i) {
        for (int j = 0; j <= n; ++j) {
          glm::dvec3 t(0.0);
          t[axis] = side;
          t[(axis + 1) % 3] = -1.0 + 2.0 * i / n;
          t[(axis + 2) % 3] = -1.0 + 2.0 * j / n;
          const glm::dvec3 p = b.centre + b.half_edges * t;
          expect_behind_buffer(buf, m, p);
          if (::testing::Test::HasFatalFailure()) return;
        }
      }
    }
  }
}

// A random rotated box in front of the test camera (looking down -z), half sizes in [0, 1.5]
// with one of them sometimes 0 (a flat slab).
Parallelepiped random_box(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const glm::quat q = glm::normalize(glm::quat(u(rng), u(rng), u(rng), u(rng)));
  const glm::mat3 r = glm::mat3_cast(q);
  Parallelepiped b;
  b.centre = glm::dvec3(u(rng) * 5.0f, u(rng) * 3.5f, -10.0f + u(rng) * 4.0f);
  for (int k = 0; k < 3; ++k)
    b.half_edges[k] = glm::dvec3(r[k]) * static_cast<double>(0.75f + 0.75f * u(rng));
  if (u(rng) > 0.5f) b.half_edges[static_cast<int>((u(rng) + 1.0f) * 1.49f)] *= 0.0;
  return b;
}

// Draws the quad a b c d (two triangles sharing the diagonal a c, with their neighbour table).
void draw_quad(OcclusionBuffer& buf, const glm::mat4& vp, const std::vector<glm::vec3>& quad) {
  const std::vector<std::uint32_t> idx = {0, 1, 2, 0, 2, 3};
  std::vector<std::uint32_t> opp(idx.size());
  ASSERT_TRUE(build_opposite_vertices(idx, opp));
  ASSERT_EQ(buf.draw(vp, quad, idx, opp), RasterStatus::ok);
}

TEST(OcclusionFootprint, HiddenBoxesAreHiddenEverywhereAndTheRectangleNeverProvesMore) {
  const glm::mat4 vp = test_view_projection();
  std::mt19937 rng(11);
  OcclusionBuffer buf;
  ASSERT_EQ(buf.resize(width, height), RasterStatus::ok);
  int hidden = 0, only_footprint = 0;
  for (int frame = 0; frame < 20; ++frame) {
    ASSERT_EQ(buf.begin(0.5f), RasterStatus::ok);
    draw_random_walls(buf, vp, rng);
    for (int i = 0; i < 200; ++i) {
      const Parallelepiped b = random_box(rng);
      const bool footprint = buf.parallelepiped_visible(vp, b);
      const bool rect = buf.box_visible(vp, hull_of(b));
      if (!rect) {
        EXPECT_FALSE(footprint) << "the rectangle proved a box hidden that the footprint did not";
      }
      if (!footprint) {
        ++hidden;
        only_footprint += rect ? 1 : 0;
        expect_hidden_everywhere(buf, vp, b);
        if (HasFatalFailure()) return;
      }
    }
  }
  EXPECT_GT(hidden, 200);         // the check above ran on many boxes
  EXPECT_GT(only_footprint, 20);  // and the footprint proves boxes the rectangle cannot
}

TEST(OcclusionFootprint, ThinDiagonalSlabBehindABandIsHiddenThoughItsRectangleIsNot) {
  const glm::mat4 vp = test_view_projection();
  OcclusionBuffer buf;
  ASSERT_EQ(buf.resize(width, height), RasterStatus::ok);
  ASSERT_EQ(buf.begin(0.5f), RasterStatus::ok);
  // A wide band along the screen diagonal at depth 4, drawn as two triangles.
  const glm::vec3 d = glm::normalize(glm::vec3(1.0f, 1.0f, 0.0f)), n(-d.y, d.x, 0.0f);
  const std::vector<glm::vec3> p = {
      -6.0f * d - 0.6f * n + glm::vec3(0, 0, -4), 6.0f * d - 0.6f * n + glm::vec3(0, 0, -4),
      6.0f * d + 0.6f * n + glm::vec3(0, 0, -4), -6.0f * d + 0.6f * n + glm::vec3(0, 0, -4)};
  draw_quad(buf, vp, p);
  // A thin slab along the same diagonal at depth 8 (twice as far, so its screen extent halves).
  Parallelepiped slab;
  slab.centre = glm::dvec3(0.0, 0.0, -8.0);
  slab.half_edges = glm::dmat3(glm::dvec3(d) * 6.0, glm::dvec3(n) * 0.3, glm::dvec3(0.0, 0.0, 0.2));
  EXPECT_TRUE(buf.box_visible(vp, hull_of(slab)));
  EXPECT_FALSE(buf.parallelepiped_visible(vp, slab));
  expect_hidden_everywhere(buf, vp, slab);
  // Wider than the band's shadow: visible.
  slab.half_edges[1] = glm::dvec3(n) * 2.0;
  EXPECT_TRUE(buf.parallelepiped_visible(vp, slab));
}

TEST(OcclusionFootprint, NearPlaneOrthographicAndNonFiniteBoxesAreNeverHidden) {
  const glm::mat4 vp = test_view_projection();
  OcclusionBuffer buf;
  ASSERT_EQ(buf.resize(width, height), RasterStatus::ok);
  ASSERT_EQ(buf.begin(0.5f), RasterStatus::ok);
  // A screen-filling wall at depth 2.
  const std::vector<glm::vec3> wall = {{-50, -50, -2}, {50, -50, -2}, {50, 50, -2}, {-50, 50, -2}};
  draw_quad(buf, vp, wall);
  Parallelepiped behind;
  behind.centre = glm::dvec3(0.0, 0.0, -6.0);
  behind.half_edges = glm::dmat3(1.0);
  EXPECT_FALSE(buf.parallelepiped_visible(vp, behind));
  Parallelepiped reaching = behind;
  reaching.half_edges[2] = glm::dvec3(0.0, 0.0, 5.8);  // from depth 0.2 (before near) to 11.8
  EXPECT_TRUE(buf.parallelepiped_visible(vp, reaching));
  Parallelepiped nan_box = behind;
  nan_box.centre.x = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(buf.parallelepiped_visible(vp, nan_box));
  // Orthographic frames: not tested on the footprint (kept).
  const glm::mat4 ortho = glm::ortho(-8.0f, 8.0f, -5.0f, 5.0f, 0.5f, 50.0f);
  ASSERT_EQ(buf.begin(0.25f, occlusion_projection(ortho, DepthConvention::standard)), RasterStatus::ok);
  draw_quad(buf, ortho, wall);
  EXPECT_TRUE(buf.parallelepiped_visible(ortho, behind));
}

}  // namespace
}  // namespace cullkit
