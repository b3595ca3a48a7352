// Convex occluders: build_convex_occluder decides closed, oriented and convex exactly;
// OcclusionBuffer::draw_convex is conservative against exact ray casts, covers every pixel square
// inside the exact silhouette (no cracks along shared edges or at vertices), at least what the
// per-triangle rules cover, with identical bits in every kernel, and declines what it cannot
// draw exactly.
#include <cullkit/raster/camera.hpp>
#include <cullkit/raster/occlusion_buffer.hpp>
#include <cullkit/scene/cpu_features.hpp>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include "occlusion_exact.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace cullkit {
namespace {

constexpr float inf = std::numeric_limits<float>::infinity();

// A box as exporters write it: four vertices of its own per face (24), two triangles per face,
// outward counter-clockwise.
void split_box(const glm::vec3& lo, const glm::vec3& hi, std::vector<glm::vec3>& p,
               std::vector<std::uint32_t>& idx) {
  std::vector<glm::vec3> corners;
  std::vector<std::uint32_t> shared;
  box_mesh(lo, hi, corners, shared);
  for (std::size_t t = 0; t < shared.size(); t += 6) {
    // Faces of box_mesh come as triangle pairs (0 a b, 0 b c): four distinct corners.
    const auto base = static_cast<std::uint32_t>(p.size());
    const std::uint32_t q[4] = {shared[t], shared[t + 1], shared[t + 2], shared[t + 5]};
    for (std::uint32_t k : q) p.push_back(corners[k]);
    for (std::uint32_t k : {0u, 1u, 2u, 0u, 2u, 3u}) idx.push_back(base + k);
  }
}

// A regular octahedron of radius r about c, outward counter-clockwise.
void octahedron(const glm::vec3& c, float r, std::vector<glm::vec3>& p, std::vector<std::uint32_t>& idx) {
  const auto base = static_cast<std::uint32_t>(p.size());
  const glm::vec3 v[6] = {{r, 0, 0}, {-r, 0, 0}, {0, r, 0}, {0, -r, 0}, {0, 0, r}, {0, 0, -r}};
  for (const glm::vec3& q : v) p.push_back(c + q);
  const std::uint32_t f[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                 {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (const auto& t : f) {
    for (std::uint32_t k : t) idx.push_back(base + k);
  }
}

struct Mesh {
  std::vector<glm::vec3> p;
  std::vector<std::uint32_t> idx;
  glm::mat4 model{1.0f};
};

// Random boxes (shared or split corners) and octahedra, rotated, 3 to 12 units in front.
std::vector<Mesh> random_convex_meshes(std::uint32_t seed, int count) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<Mesh> out;
  for (int i = 0; i < count; ++i) {
    Mesh m;
    const glm::vec3 e(0.3f + std::fabs(u(rng)) * 1.5f, 0.3f + std::fabs(u(rng)) * 1.5f,
                      0.3f + std::fabs(u(rng)) * 1.5f);
    switch (i % 3) {
      case 0:
        box_mesh(-e, e, m.p, m.idx);
        break;
      case 1:
        split_box(-e, e, m.p, m.idx);
        break;
      default:
        octahedron(glm::vec3(0.0f), e.x + 0.5f, m.p, m.idx);
    }
    const glm::quat q = glm::normalize(glm::quat(u(rng), u(rng), u(rng), u(rng)));
    m.model =
        glm::translate(glm::mat4(1.0f), glm::vec3(u(rng) * 4.0f, u(rng) * 3.0f, -7.5f + u(rng) * 4.5f)) *
        glm::mat4_cast(q);
    out.push_back(std::move(m));
  }
  return out;
}

struct Prepared {
  std::vector<glm::vec3> vertices;
  std::vector<std::uint32_t> planes;
};

Prepared prepare(const Mesh& m) {
  Prepared c;
  EXPECT_TRUE(build_convex_occluder(m.p, m.idx, c.vertices, c.planes));
  return c;
}

TEST(ConvexOccluder, BoxesWeldToSixPlanesAndOctahedraToEight) {
  Mesh shared, split, octa;
  box_mesh(glm::vec3(-1, -2, -3), glm::vec3(1, 2, 3), shared.p, shared.idx);
  split_box(glm::vec3(-1, -2, -3), glm::vec3(1, 2, 3), split.p, split.idx);
  octahedron(glm::vec3(0.5f), 2.0f, octa.p, octa.idx);
  const Prepared a = prepare(shared), b = prepare(split), c = prepare(octa);
  EXPECT_EQ(a.vertices.size(), 8u);
  EXPECT_EQ(a.planes.size(), 18u);
  EXPECT_EQ(b.vertices.size(), 8u);
  EXPECT_EQ(b.planes.size(), 18u);
  EXPECT_EQ(c.vertices.size(), 6u);
  EXPECT_EQ(c.planes.size(), 24u);
  // Every plane is turned outward: the box's centre lies inside all of them.
  for (std::size_t k = 0; k < a.planes.size(); k += 3) {
    const glm::dvec3 p0 = a.vertices[a.planes[k]], p1 = a.vertices[a.planes[k + 1]],
                     p2 = a.vertices[a.planes[k + 2]];
    EXPECT_LT(glm::dot(glm::cross(p1 - p0, p2 - p0), glm::dvec3(0.0) - p0), 0.0);
  }
}

TEST(ConvexOccluder, RefusesOpenConcaveDegenerateAndUndecidableMeshes) {
  std::vector<glm::vec3> v;
  std::vector<std::uint32_t> planes;
  Mesh box;
  box_mesh(glm::vec3(-1), glm::vec3(1), box.p, box.idx);
  // Open: one triangle missing.
  std::vector<std::uint32_t> open(box.idx.begin(), box.idx.end() - 3);
  EXPECT_FALSE(build_convex_occluder(box.p, open, v, planes));
  EXPECT_TRUE(v.empty() && planes.empty());
  // Inconsistently oriented: one triangle flipped.
  std::vector<std::uint32_t> flipped_one = box.idx;
  std::swap(flipped_one[1], flipped_one[2]);
  EXPECT_FALSE(build_convex_occluder(box.p, flipped_one, v, planes));
  // Concave: a dented box (the top face a fan about a centre pushed into the box).
  {
    Mesh dent;
    box_mesh(glm::vec3(-1), glm::vec3(1), dent.p, dent.idx);
    // box_mesh's top face (+y) is triangles 6, 7: corners 2, 6, 7, 3 (y = hi).
    dent.idx.erase(dent.idx.begin() + 18, dent.idx.begin() + 24);
    dent.p.emplace_back(0.0f, 0.5f, 0.0f);
    const std::uint32_t c = 8, ring[4] = {2, 6, 7, 3};
    for (int k = 0; k < 4; ++k) {
      dent.idx.insert(dent.idx.end(), {ring[k], ring[(k + 1) % 4], c});
    }
    EXPECT_FALSE(build_convex_occluder(dent.p, dent.idx, v, planes)) << "concave";
    // The same fan with the centre raised is convex (a roof).
    dent.p[8].y = 1.5f;
    EXPECT_TRUE(build_convex_occluder(dent.p, dent.idx, v, planes)) << "a convex roof";
    EXPECT_EQ(planes.size(), 3u * 9u);
  }
  // Two disjoint boxes.
  {
    Mesh two;
    box_mesh(glm::vec3(-1), glm::vec3(1), two.p, two.idx);
    box_mesh(glm::vec3(3), glm::vec3(4), two.p, two.idx);
    EXPECT_FALSE(build_convex_occluder(two.p, two.idx, v, planes));
  }
  // Non-finite, out of range, not a multiple of 3, degenerate.
  Mesh bad = box;
  bad.p[3].x = std::nanf("");
  EXPECT_FALSE(build_convex_occluder(bad.p, bad.idx, v, planes));
  bad = box;
  bad.idx[4] = 99;
  EXPECT_FALSE(build_convex_occluder(bad.p, bad.idx, v, planes));
  bad = box;
  bad.idx.pop_back();
  EXPECT_FALSE(build_convex_occluder(bad.p, bad.idx, v, planes));
  bad = box;
  bad.idx[1] = bad.idx[0];
  EXPECT_FALSE(build_convex_occluder(bad.p, bad.idx, v, planes));
  // Non-zero coordinates spanning more than 2^16 in magnitude are not decided (refused); zeros
  // and unused vertices do not count.
  Mesh wide, zero;
  box_mesh(glm::vec3(1e-4f, 1.0f, 1.0f), glm::vec3(1e6f, 2e6f, 3e6f), wide.p, wide.idx);
  EXPECT_FALSE(build_convex_occluder(wide.p, wide.idx, v, planes));
  box_mesh(glm::vec3(0.0f), glm::vec3(1e6f, 2e6f, 3e6f), zero.p, zero.idx);
  zero.p.push_back(glm::vec3(1e-30f));
  EXPECT_TRUE(build_convex_occluder(zero.p, zero.idx, v, planes));
}

TEST(ConvexOccluder, InwardMeshesAreTurnedOutward) {
  Mesh out, in;
  box_mesh(glm::vec3(-1, -1, -6), glm::vec3(1, 1, -4), out.p, out.idx);
  in = out;
  for (std::size_t t = 0; t < in.idx.size(); t += 3) std::swap(in.idx[t + 1], in.idx[t + 2]);
  const Prepared a = prepare(out), b = prepare(in);
  OcclusionBuffer ba, bb;
  ASSERT_EQ(ba.resize(96, 64), RasterStatus::ok);
  ASSERT_EQ(bb.resize(96, 64), RasterStatus::ok);
  ASSERT_EQ(ba.begin(0.5f), RasterStatus::ok);
  ASSERT_EQ(bb.begin(0.5f), RasterStatus::ok);
  ASSERT_EQ(ba.draw_convex(test_view_projection(), a.vertices, a.planes), RasterStatus::ok);
  ASSERT_EQ(bb.draw_convex(test_view_projection(), b.vertices, b.planes), RasterStatus::ok);
  std::vector<float> da(96 * 64), db(96 * 64);
  ASSERT_TRUE(ba.read_depth(da));
  ASSERT_TRUE(bb.read_depth(db));
  EXPECT_EQ(da, db);
  EXPECT_GT(std::count_if(da.begin(), da.end(), [](float d) { return d != inf; }), 200);
}

TEST(OcclusionConvex, ConservativeAgainstExactRays) {
  const glm::mat4 vp = test_view_projection();
  const std::vector<Mesh> meshes = random_convex_meshes(3, 24);
  OcclusionBuffer all;
  ASSERT_EQ(all.resize(120, 80), RasterStatus::ok);
  ASSERT_EQ(all.begin(0.5f), RasterStatus::ok);
  std::vector<glm::dvec4> every;
  int covered = 0;
  for (const Mesh& m : meshes) {
    const Prepared c = prepare(m);
    OcclusionBuffer one;
    ASSERT_EQ(one.resize(120, 80), RasterStatus::ok);
    ASSERT_EQ(one.begin(0.5f), RasterStatus::ok);
    ASSERT_EQ(one.draw_convex(vp * m.model, c.vertices, c.planes), RasterStatus::ok);
    ASSERT_EQ(all.draw_convex(vp * m.model, c.vertices, c.planes), RasterStatus::ok);
    std::vector<glm::dvec4> tris;
    for (std::uint32_t i : m.idx)
      tris.push_back(glm::dmat4(vp * m.model) * glm::dvec4(glm::dvec3(m.p[i]), 1.0));
    covered += expect_conservative(one, tris, 0.5);
    every.insert(every.end(), tris.begin(), tris.end());
  }
  EXPECT_GT(covered, 3000);
  EXPECT_GT(expect_conservative(all, every, 0.5), 2000);
  // Each drew, or was skipped whole behind the ones before it (OccluderDrawStats::hidden).
  EXPECT_EQ(all.stats().convex_draws + all.stats().hidden, meshes.size());
}

// Convex hull of screen points (monotone chain), counter-clockwise.
std::vector<glm::dvec2> hull(std::vector<glm::dvec2> pts) {
  std::sort(pts.begin(), pts.end(),
            [](const glm::dvec2& a, const glm::dvec2& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  std::vector<glm::dvec2> h(2 * pts.size());
  std::size_t k = 0;
  const auto turn = [](const glm::dvec2& o, const glm::dvec2& a, const glm::dvec2& b) {
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
  };
  for (std::size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && turn(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && turn(h[k - 2], h[k - 1], pts[i - 1]) <= 0) --k;
    h[k++] = pts[i - 1];
  }
  h.resize(k - 1);
  return h;
}

TEST(OcclusionConvex, CoversTheWholeSilhouetteInteriorAndMoreThanTriangles) {
  const glm::mat4 vp = test_view_projection();
  const int W = 120, H = 80;
  std::size_t convex_total = 0, triangle_total = 0, interior = 0;
  for (const Mesh& m : random_convex_meshes(5, 18)) {
    const Prepared c = prepare(m);
    const glm::mat4 mvp = vp * m.model;
    OcclusionBuffer solid, tris;
    ASSERT_EQ(solid.resize(W, H), RasterStatus::ok);
    ASSERT_EQ(tris.resize(W, H), RasterStatus::ok);
    ASSERT_EQ(solid.begin(0.5f), RasterStatus::ok);
    ASSERT_EQ(tris.begin(0.5f), RasterStatus::ok);
    ASSERT_EQ(solid.draw_convex(mvp, c.vertices, c.planes), RasterStatus::ok);
    std::vector<std::uint32_t> opp(m.idx.size());
    ASSERT_TRUE(build_opposite_vertices(m.idx, opp));
    ASSERT_EQ(tris.draw(mvp, m.p, m.idx, opp), RasterStatus::ok);
    // The exact silhouette (screen pixels, row 0 on top).
    std::vector<glm::dvec2> screen;
    for (const glm::vec3& q : m.p) {
      const glm::dvec4 cl = glm::dmat4(mvp) * glm::dvec4(glm::dvec3(q), 1.0);
      screen.emplace_back((cl.x / cl.w + 1.0) * 0.5 * W, (1.0 - cl.y / cl.w) * 0.5 * H);
    }
    const std::vector<glm::dvec2> h = hull(screen);  // counter-clockwise in (x, y) with y down
    for (int y = 0; y < H; ++y) {
      for (int x = 0; x < W; ++x) {
        const float ds = solid.depth_at(x, y), dt = tris.depth_at(x, y);
        convex_total += ds != inf;
        triangle_total += dt != inf;
        if (dt != inf) {
          EXPECT_NE(ds, inf) << "the triangles cover " << x << "," << y;
          EXPECT_LE(ds, dt * (1.0f + 1e-5f)) << x << "," << y;
        }
        // A square 0.01 px inside every hull edge must be covered.
        bool inside = true;
        for (std::size_t e = 0; e < h.size() && inside; ++e) {
          const glm::dvec2 a = h[e], b = h[(e + 1) % h.size()];
          const glm::dvec2 n = glm::normalize(glm::dvec2(-(b.y - a.y), b.x - a.x));  // inward
          for (const glm::dvec2 corner :
               {glm::dvec2(x, y), glm::dvec2(x + 1, y), glm::dvec2(x, y + 1), glm::dvec2(x + 1, y + 1)}) {
            inside = inside && glm::dot(corner - a, n) >= 0.01;
          }
        }
        interior += inside ? 1 : 0;
        if (inside) {
          EXPECT_NE(ds, inf) << "inside the silhouette: " << x << "," << y;
        }
      }
    }
  }
  EXPECT_GT(interior, 5000u);
  EXPECT_GT(convex_total, triangle_total) << "no cracks at shared vertices";
}

TEST(OcclusionConvex, KernelsGiveIdenticalBits) {
  const glm::mat4 vp = test_view_projection();
  const std::vector<Mesh> meshes = random_convex_meshes(9, 30);
  std::vector<SimdLevel> levels = {SimdLevel::scalar};
  if (cpu_has_sse41()) levels.push_back(SimdLevel::sse41);
  if (cpu_has_avx2()) levels.push_back(SimdLevel::avx2);
  if (cpu_has_avx512()) levels.push_back(SimdLevel::avx512);
  std::vector<std::vector<float>> results;
  for (SimdLevel level : levels) {
    OcclusionBuffer buf;
    ASSERT_EQ(buf.resize(200, 120, level), RasterStatus::ok);
    ASSERT_EQ(buf.begin(0.5f), RasterStatus::ok);
    for (const Mesh& m : meshes) {
      const Prepared c = prepare(m);
      ASSERT_EQ(buf.draw_convex(vp * m.model, c.vertices, c.planes), RasterStatus::ok);
    }
    results.emplace_back(200 * 120);
    ASSERT_TRUE(buf.read_depth(results.back()));
  }
  for (std::size_t i = 1; i < results.size(); ++i) EXPECT_EQ(results[i], results[0]) << "level " << i;
}

TEST(OcclusionConvex, DeclinesWhatItCannotDrawExactly) {
  Mesh box;
  box_mesh(glm::vec3(-1, -1, -3), glm::vec3(1, 1, -0.2f), box.p, box.idx);  // reaches past near 0.5
  const Prepared c = prepare(box);
  OcclusionBuffer buf;
  ASSERT_EQ(buf.resize(64, 48), RasterStatus::ok);
  ASSERT_EQ(buf.begin(0.5f), RasterStatus::ok);
  EXPECT_EQ(buf.draw_convex(test_view_projection(), c.vertices, c.planes), RasterStatus::declined);
  EXPECT_EQ(buf.stats().convex_draws, 0u);
  EXPECT_EQ(buf.count_visible_pixels({0, 0, 63, 47}, 100.0f, 1u << 30), 64u * 48u) << "nothing drawn";
  glm::mat4 bad = test_view_projection();
  bad[2][1] = std::nanf("");
  EXPECT_EQ(buf.draw_convex(bad, c.vertices, c.planes), RasterStatus::non_finite_input);
  std::vector<std::uint32_t> planes = c.planes;
  planes.back() = 100;
  EXPECT_EQ(buf.draw_convex(test_view_projection(), c.vertices, planes), RasterStatus::bad_index);
  planes.pop_back();
  EXPECT_EQ(buf.draw_convex(test_view_projection(), c.vertices, planes), RasterStatus::bad_index);
  // Orthographic frames are left to the triangles.
  ASSERT_EQ(buf.begin(0.25f, OcclusionProjection::orthographic_standard), RasterStatus::ok);
  Mesh far_box;
  box_mesh(glm::vec3(-1, -1, -6), glm::vec3(1, 1, -4), far_box.p, far_box.idx);
  const Prepared f = prepare(far_box);
  EXPECT_EQ(buf.draw_convex(test_view_projection(), f.vertices, f.planes), RasterStatus::declined);
}

}  // namespace
}  // namespace cullkit
