// OcclusionBuffer::triangles_visible(): triangles proven hidden are hidden at every point, as a
// float transform places them (dense samples, placed in float and projected in double, against
// the stored depth); the test proves at least what the box of the triangles proves, strictly more
// for triangles along an occluder's slanted edge; and it never hides a triangle reaching the near
// plane, on an orthographic frame, with an index out of range, with non-finite input or wholly off
// screen. With
// skip_back_faces, a closed box's faces turned away from the eye are not tested (mirrored
// placements included), faces seen edge-on are, and part of a box proven hidden so has every
// sample of its front faces behind the stored depth.
#include <cullkit/raster/occlusion_buffer.hpp>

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

// Every sample of every triangle (barycentric grid, edges and corners included), placed by the
// float matrix `world` and projected in double, lies behind the stored depth of its pixel.
void expect_hidden_everywhere(const OcclusionBuffer& buf, const glm::mat4& vp, const glm::mat4& world,
                              const std::vector<glm::vec3>& p, const std::vector<std::uint32_t>& idx) {
  const glm::dmat4 m(vp);
  constexpr int n = 16;
  for (std::size_t t = 0; t < idx.size(); t += 3) {
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j) {
        const float a = float(i) / n, b = float(j) / n;
        const glm::vec3 local = p[idx[t]] + a * (p[idx[t + 1]] - p[idx[t]]) + b * (p[idx[t + 2]] - p[idx[t]]);
        const glm::vec3 placed = glm::vec3(world * glm::vec4(local, 1.0f));  // float, as engines do
        expect_behind_buffer(buf, m, glm::dvec3(placed));
        if (::testing::Test::HasFatalFailure()) return;
      }
    }
  }
}

// A random patch of 1 to 8 triangles (a fan in local space) and a random rotated, scaled,
// translated placement of it.
void random_patch(std::mt19937& rng, std::vector<glm::vec3>& p, std::vector<std::uint32_t>& idx,
                  glm::mat4& world) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  p.clear(), idx.clear();
  const int n = 1 + static_cast<int>((u(rng) + 1.0f) * 3.99f);
  for (int k = 0; k < n + 2; ++k) p.emplace_back(u(rng) * 1.2f, u(rng) * 1.2f, u(rng) * 0.6f);
  for (int k = 0; k < n; ++k) idx.insert(idx.end(), {0u, std::uint32_t(k + 1), std::uint32_t(k + 2)});
  const glm::quat q = glm::normalize(glm::quat(u(rng), u(rng), u(rng), u(rng)));
  const glm::vec3 at(u(rng) * 5.0f + 300.0f, u(rng) * 3.5f - 200.0f, -10.0f + u(rng) * 4.0f + 100.0f);
  world = glm::translate(glm::mat4(1.0f), at) * glm::mat4_cast(q) *
          glm::scale(glm::mat4(1.0f), glm::vec3(1.0f + 0.5f * u(rng)));
}

TEST(OcclusionTriangles, HiddenTrianglesAreHiddenEverywhereAndTheBoxNeverProvesMore) {
  // The camera sits at (300, -200, 100) so placement rounds at magnitudes of hundreds.
  const glm::mat4 vp = test_view_projection() * glm::translate(glm::mat4(1.0f), glm::vec3(-300, 200, -100));
  std::mt19937 rng(5);
  OcclusionBuffer buf;
  ASSERT_EQ(buf.resize(width, height), RasterStatus::ok);
  int hidden = 0, only_triangles = 0;
  std::vector<glm::vec3> p;
  std::vector<std::uint32_t> idx;
  glm::mat4 world;
  for (int frame = 0; frame < 20; ++frame) {
    ASSERT_EQ(buf.begin(0.5f), RasterStatus::ok);
    draw_random_walls(buf, test_view_projection(), rng);
    for (int i = 0; i < 200; ++i) {
      random_patch(rng, p, idx, world);
      Aabb box;
      for (const glm::vec3& v : p) box.expand(glm::vec3(world * glm::vec4(v, 1.0f)));
      const glm::vec3 pad = 1e-5f * (glm::abs(box.min) + glm::abs(box.max));
      box = Aabb{box.min - pad, box.max + pad};
      const bool triangles = buf.triangles_visible(vp, world, p, idx);
      const bool rect = buf.box_visible(vp, box);
      if (!rect) {
        EXPECT_FALSE(triangles) << "the box proved triangles hidden that their own test did not";
      }
      if (!triangles) {
        ++hidden;
        only_triangles += rect ? 1 : 0;
        expect_hidden_everywhere(buf, vp, world, p, idx);
      }
    }
  }
  EXPECT_GT(hidden, 300);
  EXPECT_GT(only_triangles, 50) << "the triangles' own test proves more than their box";
}

TEST(OcclusionTriangles, SlantedStripBehindASlantedEdge) {
  // An occluder covering the lower left of the screen (a big triangle whose edge is the diagonal
  // from top-left to bottom-right), and behind it a thin strip along that edge: its box reaches
  // across the edge into the open upper right, its triangles do not.
  const glm::mat4 vp = test_view_projection();
  OcclusionBuffer buf;
  ASSERT_EQ(buf.resize(width, height), RasterStatus::ok);
  ASSERT_EQ(buf.begin(0.5f), RasterStatus::ok);
  const std::vector<glm::vec3> wall = {{-20, 15, -5}, {-20, -15, -5}, {20, -15, -5}};
  const std::vector<std::uint32_t> tri = {0, 1, 2};
  ASSERT_EQ(buf.draw(vp, wall, tri, {}), RasterStatus::ok);
  // The diagonal at depth 10: y = -0.75 x (through (-20, 15) and (20, -15)), the strip 0.6 below.
  const auto strip = [](float offset) {
    return std::vector<glm::vec3>{{-6, 4.5f - offset, -10},
                                  {6, -4.5f - offset, -10},
                                  {6, -4.5f - offset - 0.3f, -10},
                                  {-6, 4.5f - offset - 0.3f, -10}};
  };
  const std::vector<std::uint32_t> quad = {0, 1, 2, 0, 2, 3};
  const glm::mat4 id(1.0f);
  EXPECT_FALSE(buf.triangles_visible(vp, id, strip(0.6f), quad));
  Aabb box;
  for (const glm::vec3& v : strip(0.6f)) box.expand(v);
  EXPECT_TRUE(buf.box_visible(vp, box)) << "its box is not hidden";
  EXPECT_TRUE(buf.triangles_visible(vp, id, strip(-0.6f), quad)) << "across the edge it is visible";
}

TEST(OcclusionTriangles, EachRowAtItsOwnNearestDepth) {
  // A floor at y = -1 from 2 to 40 ahead, and below it, at y = -1.5, a long triangle from 6 to 20
  // ahead: hidden everywhere, since each of its points lies behind the floor on its own view ray,
  // but its far rows lie behind the floor only farther than its nearest vertex (6): the rows must
  // be tested at their own nearest depth. Raised above the floor it is visible.
  const glm::mat4 vp = test_view_projection();  // eye at the origin, looking down -z
  OcclusionBuffer buf;
  ASSERT_EQ(buf.resize(width, height), RasterStatus::ok);
  ASSERT_EQ(buf.begin(0.5f), RasterStatus::ok);
  const std::vector<glm::vec3> floor = {{-60, -1, -2}, {60, -1, -2}, {60, -1, -40}, {-60, -1, -40}};
  const std::vector<std::uint32_t> quad = {0, 1, 2, 0, 2, 3};
  std::vector<std::uint32_t> opp(quad.size());
  ASSERT_TRUE(build_opposite_vertices(quad, opp));
  ASSERT_EQ(buf.draw(vp, floor, quad, opp), RasterStatus::ok);
  const auto strip = [](float y) {
    return std::vector<glm::vec3>{{-1.5f, y, -6}, {1.5f, y, -6}, {0, y, -20}};
  };
  const std::vector<std::uint32_t> one = {0, 1, 2};
  const glm::mat4 id(1.0f);
  EXPECT_FALSE(buf.triangles_visible(vp, id, strip(-1.5f), one));
  expect_hidden_everywhere(buf, vp, id, strip(-1.5f), one);
  // At its nearest vertex's depth its far end is not hidden: one depth for the whole triangle
  // would not prove it.
  Aabb far_end;
  far_end.expand(glm::vec3(-0.2f, -1.5f, -19.0f));
  far_end.expand(glm::vec3(0.2f, -1.5f, -20.0f));
  const ProjectedBox pb = project_box(vp, far_end, 0.5f, width, height);
  ASSERT_FALSE(pb.crosses_near);
  EXPECT_TRUE(buf.rect_visible(pb.rect, 6.0f));
  EXPECT_TRUE(buf.triangles_visible(vp, id, strip(-0.5f), one)) << "above the floor";
}

TEST(OcclusionTriangles, NeverHiddenWhereTheTestDoesNotHold) {
  const glm::mat4 vp = test_view_projection();
  OcclusionBuffer buf;
  ASSERT_EQ(buf.resize(width, height), RasterStatus::ok);
  ASSERT_EQ(buf.begin(0.5f), RasterStatus::ok);
  const std::vector<glm::vec3> wall = {{-50, -50, -3}, {50, -50, -3}, {50, 50, -3}, {-50, 50, -3}};
  const std::vector<std::uint32_t> quad = {0, 1, 2, 0, 2, 3};
  std::vector<std::uint32_t> opp(quad.size());
  ASSERT_TRUE(build_opposite_vertices(quad, opp));
  ASSERT_EQ(buf.draw(vp, wall, quad, opp), RasterStatus::ok);
  const glm::mat4 id(1.0f);
  const std::vector<glm::vec3> behind = {{-1, -1, -8}, {1, -1, -8}, {0, 1, -8}};
  const std::vector<std::uint32_t> one = {0, 1, 2};
  EXPECT_FALSE(buf.triangles_visible(vp, id, behind, one)) << "the control: hidden";
  std::vector<glm::vec3> near = behind;
  near[2].z = 1.0f;  // behind the eye
  EXPECT_TRUE(buf.triangles_visible(vp, id, near, one));
  std::vector<glm::vec3> nan = behind;
  nan[1].x = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(buf.triangles_visible(vp, id, nan, one));
  std::vector<glm::vec3> far = behind;
  far[0].z = -std::numeric_limits<float>::infinity();  // w = +infinity
  EXPECT_TRUE(buf.triangles_visible(vp, id, far, one));
  EXPECT_TRUE(buf.triangles_visible(vp, id, behind, std::vector<std::uint32_t>{0, 1, 3}));
  OcclusionBuffer ortho;
  ASSERT_EQ(ortho.resize(width, height), RasterStatus::ok);
  ASSERT_EQ(ortho.begin(0.25f, OcclusionProjection::orthographic_standard), RasterStatus::ok);
  EXPECT_TRUE(ortho.triangles_visible(vp, id, behind, one));
  EXPECT_TRUE(buf.triangles_visible(vp, id, behind, {})) << "nothing on screen: kept";
  // Wholly off screen (far to the right): kept, as a rectangle off screen is (the frustum's call).
  std::vector<glm::vec3> aside = behind;
  for (glm::vec3& v : aside) v.x += 100.0f;
  EXPECT_TRUE(buf.triangles_visible(vp, id, aside, one));
  // Partly off screen: only the part on screen counts, and it is hidden.
  std::vector<glm::vec3> two = behind;
  two.insert(two.end(), aside.begin(), aside.end());
  EXPECT_FALSE(buf.triangles_visible(vp, id, two, std::vector<std::uint32_t>{0, 1, 2, 3, 4, 5}));
}

// The triangles of a closed box (outward, counter-clockwise) whose outward normal is `normal`.
std::vector<std::uint32_t> face_of(const std::vector<glm::vec3>& p, const std::vector<std::uint32_t>& idx,
                                   const glm::vec3& normal) {
  std::vector<std::uint32_t> out;
  for (std::size_t t = 0; t < idx.size(); t += 3) {
    const glm::vec3 n = glm::cross(p[idx[t + 1]] - p[idx[t]], p[idx[t + 2]] - p[idx[t]]);
    if (glm::dot(glm::normalize(n), normal) > 0.99f) out.insert(out.end(), {idx[t], idx[t + 1], idx[t + 2]});
  }
  return out;
}

TEST(OcclusionTriangles, BackFacesOfAClosedMeshAreNotTested) {
  const glm::mat4 vp = test_view_projection();  // eye at the origin, looking down -z
  OcclusionBuffer empty;
  ASSERT_EQ(empty.resize(width, height), RasterStatus::ok);
  ASSERT_EQ(empty.begin(0.5f), RasterStatus::ok);
  std::vector<glm::vec3> p;
  std::vector<std::uint32_t> idx;
  box_mesh(glm::vec3(-1.0f), glm::vec3(1.0f), p, idx);
  const std::vector<std::uint32_t> far_face = face_of(p, idx, {0, 0, -1}),
                                   near_face = face_of(p, idx, {0, 0, 1});
  ASSERT_EQ(far_face.size(), 6u);
  for (const bool mirrored : {false, true}) {
    // Mirrored: x -> -x, which turns the mesh's winding inward in world space.
    const glm::mat4 world = glm::translate(glm::mat4(1.0f), glm::vec3(0.3f, 0.2f, -8.0f)) *
                            glm::scale(glm::mat4(1.0f), glm::vec3(mirrored ? -1.0f : 1.0f, 1.0f, 1.0f));
    EXPECT_TRUE(empty.triangles_visible(vp, world, p, far_face)) << "tested: nothing hides it";
    EXPECT_FALSE(empty.triangles_visible(vp, world, p, far_face, true)) << "a back face: not tested";
    EXPECT_TRUE(empty.triangles_visible(vp, world, p, near_face, true)) << "a front face is tested";
  }
  // Seen edge-on (the eye in the plane x = 1 of a side face): tested, never skipped.
  const glm::mat4 edge_on = glm::translate(glm::mat4(1.0f), glm::vec3(-1.0f, 0.0f, -8.0f));
  EXPECT_TRUE(empty.triangles_visible(vp, edge_on, p, face_of(p, idx, {1, 0, 0}), true));
  // Turned away by 1e-6, less than a float placement at magnitude 8 may move it: tested too.
  const glm::mat4 nearly = glm::translate(glm::mat4(1.0f), glm::vec3(-1.0f + 1e-6f, 0.0f, -8.0f));
  EXPECT_TRUE(empty.triangles_visible(vp, nearly, p, face_of(p, idx, {1, 0, 0}), true));
  const glm::mat4 clearly = glm::translate(glm::mat4(1.0f), glm::vec3(-0.99f, 0.0f, -8.0f));
  EXPECT_FALSE(empty.triangles_visible(vp, clearly, p, face_of(p, idx, {1, 0, 0}), true)) << "turned away";
}

TEST(OcclusionTriangles, ClosedBoxesHiddenWithoutTheirBackFacesHaveHiddenFrontFaces) {
  const glm::mat4 vp = test_view_projection();
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  OcclusionBuffer buf;
  ASSERT_EQ(buf.resize(width, height), RasterStatus::ok);
  std::vector<glm::vec3> p;
  std::vector<std::uint32_t> idx;
  box_mesh(glm::vec3(-0.5f), glm::vec3(0.5f), p, idx);
  int hidden = 0, only_skipping = 0;
  for (int frame = 0; frame < 20; ++frame) {
    ASSERT_EQ(buf.begin(0.5f), RasterStatus::ok);
    draw_random_walls(buf, vp, rng);
    for (int i = 0; i < 100; ++i) {
      const glm::quat q = glm::normalize(glm::quat(u(rng), u(rng), u(rng), u(rng)));
      const glm::vec3 s(0.5f + std::fabs(u(rng)), 0.5f + std::fabs(u(rng)), u(rng) > 0.0f ? 1.0f : -1.0f);
      const glm::mat4 world =
          glm::translate(glm::mat4(1.0f), glm::vec3(u(rng) * 5.0f, u(rng) * 3.5f, -10.0f + u(rng) * 4.0f)) *
          glm::mat4_cast(q) * glm::scale(glm::mat4(1.0f), s);
      // A cluster of the box: a random half of its triangles (the rest of the box still hides
      // its back faces).
      std::vector<std::uint32_t> cluster;
      for (std::size_t t = 0; t < idx.size(); t += 3) {
        if (u(rng) > 0.0f) cluster.insert(cluster.end(), {idx[t], idx[t + 1], idx[t + 2]});
      }
      if (buf.triangles_visible(vp, world, p, cluster, true)) continue;
      ++hidden;
      only_skipping += buf.triangles_visible(vp, world, p, cluster) ? 1 : 0;
      // Its front faces (in world space, from the double placement) are hidden everywhere.
      std::vector<std::uint32_t> front;
      for (std::size_t t = 0; t < cluster.size(); t += 3) {
        const glm::dvec3 a(world * glm::vec4(p[cluster[t]], 1.0f)),
            b(world * glm::vec4(p[cluster[t + 1]], 1.0f)), c(world * glm::vec4(p[cluster[t + 2]], 1.0f));
        const double facing =
            glm::dot(glm::cross(b - a, c - a), -a) * (glm::determinant(glm::mat3(world)) > 0 ? 1 : -1);
        if (facing >= 0.0) front.insert(front.end(), {cluster[t], cluster[t + 1], cluster[t + 2]});
      }
      expect_hidden_everywhere(buf, vp, world, p, front);
    }
  }
  EXPECT_GT(hidden, 100);
  EXPECT_GT(only_skipping, 0) << "skipping the back faces proves boxes hidden that testing them does not";
}

}  // namespace
}  // namespace cullkit
