// Convex parts: build_convex_parts splits a mesh of separate closed convex solids (a tower with
// a setback) into one convex occluder per part and refuses anything else; the parts drawn with
// draw_convex are conservative against exact ray casts of the whole mesh and cover at least what
// its triangles cover. And draw_convex draws small far solids (planes set up from edge vectors)
// conservatively instead of declining them.
#include <cullkit/raster/camera.hpp>
#include <cullkit/raster/occlusion_buffer.hpp>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "occlusion_exact.hpp"

#include <cmath>
#include <limits>
#include <vector>

namespace cullkit {
namespace {

constexpr float inf = std::numeric_limits<float>::infinity();

struct Parts {
  std::vector<glm::vec3> vertices;
  std::vector<std::uint32_t> planes, vertex_begin, plane_begin;
  bool ok{false};
};

Parts split(const std::vector<glm::vec3>& p, const std::vector<std::uint32_t>& idx) {
  Parts r;
  r.ok = build_convex_parts(p, idx, r.vertices, r.planes, r.vertex_begin, r.plane_begin);
  return r;
}

// A tower as the city generator builds it: a base box and a narrower box standing on its top
// face (touching it, sharing no vertex position), in one primitive.
void tower(const glm::vec3& c, std::vector<glm::vec3>& p, std::vector<std::uint32_t>& idx) {
  box_mesh(c + glm::vec3(-1.0f, 0.0f, -1.0f), c + glm::vec3(1.0f, 1.4f, 1.0f), p, idx);
  box_mesh(c + glm::vec3(-0.6f, 1.4f, -0.6f), c + glm::vec3(0.6f, 2.0f, 0.6f), p, idx);
}

TEST(ConvexParts, SplitsSeparateConvexSolids) {
  std::vector<glm::vec3> p;
  std::vector<std::uint32_t> idx;
  tower(glm::vec3(0.0f), p, idx);
  const Parts t = split(p, idx);
  ASSERT_TRUE(t.ok);
  ASSERT_EQ(t.vertex_begin, (std::vector<std::uint32_t>{0, 8, 16}));
  ASSERT_EQ(t.plane_begin, (std::vector<std::uint32_t>{0, 18, 36}));
  // Each part's planes index its own vertices, and every part's vertices are one box's corners.
  for (std::size_t k = 0; k < 2; ++k) {
    for (std::uint32_t q = t.plane_begin[k]; q < t.plane_begin[k + 1]; ++q) {
      EXPECT_LT(t.planes[q], t.vertex_begin[k + 1] - t.vertex_begin[k]);
    }
  }
  float top = -inf;
  for (std::uint32_t v = t.vertex_begin[1]; v < t.vertex_begin[2]; ++v) top = std::max(top, t.vertices[v].y);
  EXPECT_EQ(top, 2.0f) << "the second part is the upper box";
  // Three parts, one of them given by split vertices (as exporters write boxes): welded.
  box_mesh(glm::vec3(5.0f), glm::vec3(6.0f), p, idx);
  std::vector<glm::vec3> q = p;
  std::vector<std::uint32_t> qi = idx;
  for (std::size_t k = qi.size() - 36; k < qi.size(); ++k) {  // the last box: a vertex per corner use
    q.push_back(q[qi[k]]);
    qi[k] = static_cast<std::uint32_t>(q.size() - 1);
  }
  const Parts three = split(q, qi);
  ASSERT_TRUE(three.ok);
  EXPECT_EQ(three.vertex_begin.size(), 4u);
  EXPECT_EQ(three.vertex_begin.back(), 24u);
}

TEST(ConvexParts, RefusesOnePartTouchingPartsConcavePartsAndBadInput) {
  std::vector<std::uint32_t> planes;
  const auto refused = [](const std::vector<glm::vec3>& p, const std::vector<std::uint32_t>& idx) {
    const Parts r = split(p, idx);
    return !r.ok && r.vertices.empty() && r.planes.empty() &&
           r.vertex_begin == std::vector<std::uint32_t>{0} && r.plane_begin == std::vector<std::uint32_t>{0};
  };
  std::vector<glm::vec3> one;
  std::vector<std::uint32_t> one_idx;
  box_mesh(glm::vec3(0.0f), glm::vec3(1.0f), one, one_idx);
  EXPECT_TRUE(refused(one, one_idx)) << "a single part is build_convex_occluder's";
  // Two boxes sharing a corner position: one part, not a closed convex solid.
  std::vector<glm::vec3> corner = one;
  std::vector<std::uint32_t> corner_idx = one_idx;
  box_mesh(glm::vec3(1.0f), glm::vec3(2.0f), corner, corner_idx);
  EXPECT_TRUE(refused(corner, corner_idx));
  // A convex part and an open one (a box missing a triangle).
  std::vector<glm::vec3> open = one;
  std::vector<std::uint32_t> open_idx = one_idx;
  box_mesh(glm::vec3(3.0f), glm::vec3(4.0f), open, open_idx);
  open_idx.resize(open_idx.size() - 3);
  EXPECT_TRUE(refused(open, open_idx));
  // More than 16 parts.
  std::vector<glm::vec3> many;
  std::vector<std::uint32_t> many_idx;
  for (int k = 0; k < 17; ++k)
    box_mesh(glm::vec3(3.0f * k, 0, 0), glm::vec3(3.0f * k + 1, 1, 1), many, many_idx);
  EXPECT_TRUE(refused(many, many_idx));
  many_idx.resize(many_idx.size() - 36);
  EXPECT_TRUE(split(many, many_idx).ok) << "16 parts";
  // Non-finite positions, indices out of range, a count not a multiple of 3.
  std::vector<glm::vec3> bad;
  std::vector<std::uint32_t> bad_idx;
  tower(glm::vec3(0.0f), bad, bad_idx);
  EXPECT_TRUE(split(bad, bad_idx).ok);
  bad[3].y = std::nanf("");
  EXPECT_TRUE(refused(bad, bad_idx));
  bad[3].y = inf;
  EXPECT_TRUE(refused(bad, bad_idx));
  bad[3].y = 1.0f;
  bad_idx[7] = 1000;
  EXPECT_TRUE(refused(bad, bad_idx));
  bad_idx[7] = 0;
  bad_idx.pop_back();
  EXPECT_TRUE(refused(bad, bad_idx));
  EXPECT_TRUE(refused({}, {}));
}

TEST(ConvexParts, DrawnPartsAreConservativeAndCoverWhatTheTrianglesCover) {
  const glm::mat4 vp = test_view_projection();
  const int W = 150, H = 100;
  int covered = 0;
  std::size_t part_pixels = 0, triangle_pixels = 0;
  for (int i = 0; i < 6; ++i) {
    std::vector<glm::vec3> p;
    std::vector<std::uint32_t> idx;
    tower(glm::vec3(0.0f), p, idx);
    const Parts t = split(p, idx);
    ASSERT_TRUE(t.ok);
    const glm::mat4 model =
        glm::translate(glm::mat4(1.0f), glm::vec3(-2.5f + i, -1.5f + 0.3f * i, -4.0f - i)) *
        glm::rotate(glm::mat4(1.0f), 0.4f * i + 0.2f, glm::vec3(0.3f, 1.0f, 0.1f));
    const glm::mat4 mvp = vp * model;
    OcclusionBuffer parts, tris;
    ASSERT_EQ(parts.resize(W, H), RasterStatus::ok);
    ASSERT_EQ(tris.resize(W, H), RasterStatus::ok);
    ASSERT_EQ(parts.begin(0.5f), RasterStatus::ok);
    ASSERT_EQ(tris.begin(0.5f), RasterStatus::ok);
    for (std::size_t k = 0; k + 1 < t.vertex_begin.size(); ++k) {
      ASSERT_EQ(parts.draw_convex(mvp,
                                  std::span<const glm::vec3>(t.vertices.data() + t.vertex_begin[k],
                                                             t.vertex_begin[k + 1] - t.vertex_begin[k]),
                                  std::span<const std::uint32_t>(t.planes.data() + t.plane_begin[k],
                                                                 t.plane_begin[k + 1] - t.plane_begin[k])),
                RasterStatus::ok);
    }
    std::vector<std::uint32_t> opp(idx.size());
    ASSERT_TRUE(build_opposite_vertices(idx, opp));
    ASSERT_EQ(tris.draw(mvp, p, idx, opp), RasterStatus::ok);
    std::vector<glm::dvec4> exact;
    for (std::uint32_t k : idx) exact.push_back(glm::dmat4(mvp) * glm::dvec4(glm::dvec3(p[k]), 1.0));
    covered += expect_conservative(parts, exact, 0.5);
    for (int y = 0; y < H; ++y) {
      for (int x = 0; x < W; ++x) {
        const float dp = parts.depth_at(x, y), dt = tris.depth_at(x, y);
        part_pixels += dp != inf;
        triangle_pixels += dt != inf;
        if (dt != inf) {
          EXPECT_LE(dp, dt * (1.0f + 1e-5f)) << "the triangles cover " << x << "," << y;
        }
      }
    }
  }
  EXPECT_GT(covered, 1500);
  EXPECT_GE(part_pixels, triangle_pixels);
}

// A box seen from far away with a wide lens: each face's clip vertices are huge next to its size,
// so the plane from three clip vertices is too ill-conditioned to use; from edge vectors it is not.
TEST(ConvexParts, SmallFarSolidsAreDrawnConservatively) {
  const int W = 2048, H = 1024;
  const glm::mat4 vp = perspective_matrix(glm::radians(90.0f), 2.0f, 0.5f, 1e6f, DepthConvention::standard) *
                       look_at_matrix(glm::vec3(0, 300, 0), glm::vec3(0, 290, -1000), glm::vec3(0, 1, 0));
  int drawn = 0, covered = 0;
  for (int i = 0; i < 8; ++i) {
    std::vector<glm::vec3> p;
    std::vector<std::uint32_t> idx;
    const float d = 20000.0f + 5000.0f * i;
    const glm::vec3 c(-12000.0f + 3000.0f * i, 0.0f, -d);
    box_mesh(c - glm::vec3(50.0f, 0.0f, 50.0f), c + glm::vec3(50.0f, 240.0f, 50.0f), p, idx);
    std::vector<glm::vec3> v;
    std::vector<std::uint32_t> planes;
    ASSERT_TRUE(build_convex_occluder(p, idx, v, planes));
    OcclusionBuffer buf;
    ASSERT_EQ(buf.resize(W, H), RasterStatus::ok);
    ASSERT_EQ(buf.begin(0.5f), RasterStatus::ok);
    const RasterStatus s = buf.draw_convex(vp, v, planes);
    ASSERT_EQ(s, RasterStatus::ok) << "box " << i;
    drawn += static_cast<int>(buf.stats().convex_draws);
    std::vector<glm::dvec4> exact;
    for (std::uint32_t k : idx) exact.push_back(glm::dmat4(vp) * glm::dvec4(glm::dvec3(p[k]), 1.0));
    covered += expect_conservative(buf, exact, 0.5);
  }
  EXPECT_EQ(drawn, 8);
  EXPECT_GT(covered, 20);
}

}  // namespace
}  // namespace cullkit
