// Convex occluders drawn with their planes' adjacency (build_convex_occluder's masks):
// draw_convex then tests only the silhouette's front-back pairs. The masks are right (a box's
// face meets four others, an octahedron's three); the pixels are those of the all-pairs draw, no
// fewer, at the same depth, and conservative against exact ray casts; and a 14-plane cut box,
// which the all-pairs draw declines (49 pairs), is drawn and conservative.
#include <cullkit/raster/camera.hpp>
#include <cullkit/raster/occlusion_buffer.hpp>
#include <cullkit/scene/inner_polytope.hpp>
#include <cullkit/scene/mesh_generators.hpp>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include "occlusion_exact.hpp"

#include <bit>
#include <limits>
#include <random>
#include <vector>

namespace cullkit {
namespace {

constexpr float inf = std::numeric_limits<float>::infinity();

struct Solid {
  std::vector<glm::vec3> p;
  std::vector<std::uint32_t> idx;
  glm::mat4 model{1.0f};
};

struct Prepared {
  std::vector<glm::vec3> vertices;
  std::vector<std::uint32_t> planes, adjacent;
};

Prepared prepare(const Solid& s) {
  Prepared c;
  EXPECT_TRUE(build_convex_occluder(s.p, s.idx, c.vertices, c.planes, c.adjacent));
  return c;
}

// Boxes, octahedra (from make_platonic) and the cut boxes inside spheres, rotated, 3 to 12 units
// in front of test_view_projection()'s eye.
std::vector<Solid> random_solids(std::uint32_t seed, int count) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const Primitive sphere = make_uv_sphere(1.6f, 24, 12);
  const std::optional<InnerPolytope> cut = inner_polytope(sphere.positions, sphere.indices);
  EXPECT_TRUE(cut.has_value() && cut->corner_cut > 0.0f);
  std::vector<Solid> out;
  for (int i = 0; i < count; ++i) {
    Solid s;
    if (i % 3 == 0) {
      box_mesh(-glm::vec3(0.3f + std::fabs(u(rng)), 0.3f + std::fabs(u(rng)), 0.3f + std::fabs(u(rng))),
               glm::vec3(0.4f, 0.9f, 1.2f), s.p, s.idx);
    } else if (i % 3 == 1) {
      const Primitive o = make_platonic(PlatonicSolid::octahedron);
      s.p = o.positions, s.idx = o.indices;
      for (glm::vec3& v : s.p) v *= 1.5f;
    } else if (cut) {
      s.p = cut->positions, s.idx = cut->indices;
    }
    const glm::quat q = glm::normalize(glm::quat(u(rng), u(rng), u(rng), u(rng)));
    s.model =
        glm::translate(glm::mat4(1.0f), glm::vec3(u(rng) * 4.0f, u(rng) * 3.0f, -7.5f + u(rng) * 4.5f)) *
        glm::mat4_cast(q);
    out.push_back(std::move(s));
  }
  return out;
}

TEST(ConvexSilhouette, AdjacencyMasks) {
  Solid box;
  box_mesh(glm::vec3(-1, -2, -3), glm::vec3(1, 2, 3), box.p, box.idx);
  const Prepared b = prepare(box);
  ASSERT_EQ(b.adjacent.size(), 6u);
  for (std::size_t k = 0; k < 6; ++k) {
    EXPECT_EQ(std::popcount(b.adjacent[k]), 4) << "a box face meets four others";
    EXPECT_EQ((b.adjacent[k] >> k) & 1u, 0u) << "not itself";
    for (std::size_t j = 0; j < 6; ++j) EXPECT_EQ((b.adjacent[k] >> j) & 1u, (b.adjacent[j] >> k) & 1u);
  }
  const Primitive o = make_platonic(PlatonicSolid::octahedron);
  std::vector<glm::vec3> v;
  std::vector<std::uint32_t> planes, adjacent;
  ASSERT_TRUE(build_convex_occluder(o.positions, o.indices, v, planes, adjacent));
  ASSERT_EQ(adjacent.size(), 8u);
  for (const std::uint32_t m : adjacent) EXPECT_EQ(std::popcount(m), 3);
}

TEST(ConvexSilhouette, SamePixelsConservativeAndCutBoxesDrawn) {
  const glm::mat4 vp = test_view_projection();
  const int W = 120, H = 80;
  int covered = 0, cut_drawn = 0;
  for (const Solid& s : random_solids(4, 30)) {
    const Prepared c = prepare(s);
    const glm::mat4 mvp = vp * s.model;
    OcclusionBuffer pairs, silhouette;
    ASSERT_EQ(pairs.resize(W, H), RasterStatus::ok);
    ASSERT_EQ(silhouette.resize(W, H), RasterStatus::ok);
    ASSERT_EQ(pairs.begin(0.5f), RasterStatus::ok);
    ASSERT_EQ(silhouette.begin(0.5f), RasterStatus::ok);
    const RasterStatus all = pairs.draw_convex(mvp, c.vertices, c.planes);
    ASSERT_EQ(silhouette.draw_convex(mvp, c.vertices, c.planes, c.adjacent), RasterStatus::ok);
    if (c.planes.size() == 3 * 14) {
      EXPECT_EQ(all, RasterStatus::declined) << "49 front-back pairs";
      ++cut_drawn;
    } else {
      ASSERT_EQ(all, RasterStatus::ok);
      for (int y = 0; y < H; ++y) {
        for (int x = 0; x < W; ++x) {
          const float dp = pairs.depth_at(x, y), ds = silhouette.depth_at(x, y);
          if (dp != inf) {
            EXPECT_EQ(ds, dp) << "a pixel of the all-pairs draw at " << x << "," << y;
          }
        }
      }
    }
    std::vector<glm::dvec4> tris;
    for (std::uint32_t i : s.idx) tris.push_back(glm::dmat4(mvp) * glm::dvec4(glm::dvec3(s.p[i]), 1.0));
    covered += expect_conservative(silhouette, tris, 0.5);
  }
  EXPECT_EQ(cut_drawn, 10);
  EXPECT_GT(covered, 3000);
  // A mask of the wrong size is refused.
  const Prepared c = prepare(random_solids(1, 1)[0]);
  OcclusionBuffer buf;
  ASSERT_EQ(buf.resize(W, H), RasterStatus::ok);
  ASSERT_EQ(buf.begin(0.5f), RasterStatus::ok);
  const std::vector<std::uint32_t> short_mask(c.adjacent.begin(), c.adjacent.end() - 1);
  EXPECT_EQ(buf.draw_convex(vp, c.vertices, c.planes, short_mask), RasterStatus::bad_index);
}

}  // namespace
}  // namespace cullkit
