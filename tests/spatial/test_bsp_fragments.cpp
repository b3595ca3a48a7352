// Split-mode geometry BSP (BspConfig::split_triangles): the fragment painter's order is exact
// along brute-force rays from random eyes (and the plain BSP's is not for straddled triangles),
// fragments tile their source triangles, a painter's render equals per-pixel closest hits,
// byte-identical builds for any thread count, bad input, and the order_exact() / limit contract.
#include <cullkit/oracle/raster_check.hpp>
#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/mesh_generators.hpp>
#include <cullkit/spatial/bsp.hpp>
#include <cullkit/spatial/build_error.hpp>
#include <cullkit/spatial/triangle_intersector.hpp>

#include "ray_triangle_double.hpp"
#include "spatial_test_support.hpp"
#include "test_data.hpp"

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <cstring>
#include <limits>
#include <random>

namespace {

using namespace cullkit;

constexpr std::size_t divisor = static_cast<std::size_t>(cullkit::test::sanitizer_divisor());

struct Soup {
  std::vector<glm::vec3> positions;
  std::vector<std::uint32_t> indices;
  [[nodiscard]] TriangleMeshView view() const { return TriangleMeshView{positions, indices}; }
  [[nodiscard]] Aabb bounds() const {
    Aabb b;
    for (const glm::vec3& p : positions) b.expand(p);
    return b;
  }
};

// n triangles with centres uniform in [-extent, extent]^3 and corners within `size` of the
// centre: at these densities most triangles cut through several others.
Soup random_soup(std::size_t n, std::uint32_t seed, float extent = 10.0f, float size = 4.0f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> pos(-extent, extent);
  std::uniform_real_distribution<float> off(-size, size);
  Soup s;
  for (std::size_t t = 0; t < n; ++t) {
    const glm::vec3 c(pos(rng), pos(rng), pos(rng));
    for (int k = 0; k < 3; ++k) {
      s.indices.push_back(static_cast<std::uint32_t>(s.positions.size()));
      s.positions.push_back(c + glm::vec3(off(rng), off(rng), off(rng)));
    }
  }
  return s;
}

using test::ray_triangle;

double ray_triangle(const glm::dvec3& o, const glm::dvec3& d, const std::array<glm::vec3, 3>& v) {
  return ray_triangle(o, d, glm::dvec3(v[0]), glm::dvec3(v[1]), glm::dvec3(v[2]));
}

std::array<glm::vec3, 3> triangle(const TriangleMeshView& mesh, std::size_t t) {
  return {mesh.vertex(t, 0), mesh.vertex(t, 1), mesh.vertex(t, 2)};
}

// Ranks of the fragments in back-to-front and front-to-back order from `eye`.
struct FragmentRanks {
  std::vector<int> btf, ftb;
};
FragmentRanks fragment_ranks(const Bsp& bsp, const glm::vec3& eye) {
  FragmentRanks r;
  r.btf.assign(bsp.fragments().size(), -1);
  r.ftb.assign(bsp.fragments().size(), -1);
  int next = 0;
  bsp.back_to_front_fragments(eye, [&](std::uint32_t f) {
    EXPECT_EQ(r.btf[f], -1) << "fragment " << f << " twice";
    r.btf[f] = next++;
    return true;
  });
  EXPECT_EQ(static_cast<std::size_t>(next), bsp.fragments().size());
  next = 0;
  bsp.front_to_back_fragments(eye, [&](std::uint32_t f) {
    EXPECT_EQ(r.ftb[f], -1) << "fragment " << f << " twice";
    r.ftb[f] = next++;
    return true;
  });
  EXPECT_EQ(static_cast<std::size_t>(next), bsp.fragments().size());
  return r;
}

// Ranks of the primitives (sources) in the primitive-level back-to-front order.
std::vector<int> primitive_ranks(const Bsp& bsp, const glm::vec3& eye, QueryScratch& scratch) {
  std::vector<int> rank(bsp.size(), -1);
  int next = 0;
  bsp.back_to_front(
      eye,
      [&](PrimitiveId id) {
        EXPECT_EQ(rank[id], -1) << "primitive " << id << " twice";
        rank[id] = next++;
        return true;
      },
      scratch);
  return rank;
}

struct Hit {
  double t;
  std::uint32_t item;
};

// Sorted hits of the ray with every item of `items` (fragments or triangles).
template <class Corners>
std::vector<Hit> ray_hits(const glm::dvec3& o, const glm::dvec3& d, std::size_t count, Corners&& corners) {
  std::vector<Hit> hits;
  for (std::size_t i = 0; i < count; ++i) {
    const double t = ray_triangle(o, d, corners(i));
    if (std::isfinite(t)) hits.push_back({t, static_cast<std::uint32_t>(i)});
  }
  std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return a.t < b.t; });
  return hits;
}

struct OrderCheck {
  std::size_t pairs{0};       // ordered pairs checked (hits farther apart than the tolerance)
  std::size_t violations{0};  // pairs in the wrong order
  std::size_t violations_outside_allowed{0};
};

// For every pair of hits (near i, far j) farther apart than `tol`: back to front draws j before
// i, front to back visits i before j. allowed(i, j) marks pairs the contract exempts.
template <class Allowed>
void check_pairs(const std::vector<Hit>& hits, std::span<const int> btf, std::span<const int> ftb, double tol,
                 Allowed&& allowed, OrderCheck& out) {
  for (std::size_t i = 0; i < hits.size(); ++i) {
    for (std::size_t j = i + 1; j < hits.size(); ++j) {
      if (hits[j].t - hits[i].t <= tol) continue;
      ++out.pairs;
      const std::uint32_t a = hits[i].item, b = hits[j].item;
      const bool wrong = !(btf[b] < btf[a]) || (!ftb.empty() && !(ftb[a] < ftb[b]));
      if (!wrong) continue;
      ++out.violations;
      if (!allowed(a, b)) ++out.violations_outside_allowed;
    }
  }
}

// Random eyes in and around the scene, rays aimed at random fragment centroids (plus jitter).
template <class PerEye>
void for_random_views(const Bsp& bsp, const Aabb& box, int eyes, int rays_per_eye, std::uint32_t seed,
                      PerEye&& per_ray) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.75f, 0.75f);
  std::normal_distribution<float> g(0.0f, 1.0f);
  const glm::vec3 c = box.center(), h = box.max - box.min;
  const float jitter = 0.01f * glm::length(h);
  std::uniform_int_distribution<std::size_t> pick(0, bsp.fragments().size() - 1);
  for (int e = 0; e < eyes; ++e) {
    const glm::vec3 eye = c + glm::vec3(u(rng), u(rng), u(rng)) * h;
    const FragmentRanks ranks = fragment_ranks(bsp, eye);
    for (int r = 0; r < rays_per_eye; ++r) {
      const BspFragment& f = bsp.fragments()[pick(rng)];
      const glm::vec3 target = (f.corners[0] + f.corners[1] + f.corners[2]) / 3.0f;
      glm::dvec3 dir = glm::dvec3(target + jitter * glm::vec3(g(rng), g(rng), g(rng)) - eye);
      if (glm::length(dir) == 0.0) continue;
      dir = glm::normalize(dir);
      per_ray(eye, glm::dvec3(eye), dir, ranks);
    }
  }
}

// The exactness check of a split BSP over `mesh`; also asserts the plain BSP (one primitive per
// leaf) gets straddled triangles out of order (so the check has teeth) and in order otherwise.
void expect_exact_fragment_order(const TriangleMeshView& mesh, const BspConfig& split_cfg, int eyes,
                                 int rays_per_eye, std::uint32_t seed, bool expect_plain_violations) {
  const Bsp bsp = Bsp::build(mesh, split_cfg);
  ASSERT_TRUE(bsp.splits_triangles());
  ASSERT_TRUE(bsp.order_exact()) << bsp.inexact_fragments() << " inexact of " << bsp.fragments().size();
  ASSERT_GT(bsp.fragments().size(), mesh.triangle_count()) << "straddling triangles must be cut";
  Aabb box;
  for (const glm::vec3& p : mesh.positions) box.expand(p);
  const double tol = 1e-4 * glm::length(box.max - box.min);
  const auto frags = bsp.fragments();
  OrderCheck split;
  for_random_views(
      bsp, box, eyes, rays_per_eye, seed,
      [&](const glm::vec3&, const glm::dvec3& o, const glm::dvec3& d, const FragmentRanks& ranks) {
        const auto hits = ray_hits(o, d, frags.size(), [&](std::size_t i) { return frags[i].corners; });
        check_pairs(
            hits, ranks.btf, ranks.ftb, tol, [](std::uint32_t, std::uint32_t) { return false; }, split);
      });
  EXPECT_GT(split.pairs, static_cast<std::size_t>(eyes * rays_per_eye) / 4) << "rays must see overlaps";
  EXPECT_EQ(split.violations, 0u) << "of " << split.pairs << " pairs";

  // The plain geometry BSP with one primitive per leaf: exact only for unstraddled triangles.
  BspConfig plain_cfg;
  plain_cfg.max_leaf_size = 1;
  const Bsp plain = Bsp::build(mesh, plain_cfg);
  // Leaves the reference budget stopped hold several triangles in storage order: the plain
  // BSP's order is exact only for unstraddled triangles that do not share such a leaf.
  std::vector<std::uint32_t> shared_leaf(mesh.triangle_count(), BspNode::none);
  for (std::uint32_t node = 0; node < plain.nodes().size(); ++node) {
    const BspNode& nd = plain.nodes()[node];
    if (!nd.leaf() || nd.count < 2) continue;
    for (std::uint32_t r = nd.first; r < nd.first + nd.count; ++r) shared_leaf[plain.references()[r]] = node;
  }
  QueryScratch scratch;
  OrderCheck plain_check;
  std::mt19937 rng(seed + 1);
  std::uniform_real_distribution<float> u(-0.75f, 0.75f);
  const glm::vec3 c = box.center(), h = box.max - box.min;
  std::uniform_int_distribution<std::size_t> pick(0, mesh.triangle_count() - 1);
  for (int e = 0; e < eyes; ++e) {
    const glm::vec3 eye = c + glm::vec3(u(rng), u(rng), u(rng)) * h;
    const std::vector<int> rank = primitive_ranks(plain, eye, scratch);
    for (int r = 0; r < rays_per_eye; ++r) {
      const auto tri = triangle(mesh, pick(rng));
      const glm::dvec3 d = glm::normalize(glm::dvec3((tri[0] + tri[1] + tri[2]) / 3.0f - eye));
      const auto hits = ray_hits(glm::dvec3(eye), d, mesh.triangle_count(),
                                 [&](std::size_t i) { return triangle(mesh, i); });
      check_pairs(
          hits, rank, {}, tol,
          [&](std::uint32_t a, std::uint32_t b) {
            return plain.straddled(a) || plain.straddled(b) ||
                   (shared_leaf[a] != BspNode::none && shared_leaf[a] == shared_leaf[b]);
          },
          plain_check);
    }
  }
  EXPECT_EQ(plain_check.violations_outside_allowed, 0u)
      << "unstraddled triangles not sharing a stopped leaf are in order (of " << plain_check.violations
      << ")";
  if (expect_plain_violations) {
    EXPECT_GT(plain_check.violations, 0u)
        << "the plain BSP must misorder straddled triangles here, of " << plain_check.pairs << " pairs";
  }
}

TEST(BspFragments, OrderIsExactOnRandomInterpenetratingSoups) {
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(seed);
    const Soup soup = random_soup(400 / divisor + 20, seed);
    BspConfig cfg;
    cfg.split_triangles = true;
    cfg.max_reference_factor = 64.0f;
    expect_exact_fragment_order(soup.view(), cfg, 12, 200 / static_cast<int>(divisor), 10 + seed, true);
  }
}

// Closed convex meshes (spheres, some intersecting, one turned inside out) inside a room (a box
// seen from inside): their fragments form convex leaves (every fragment behind, or in front of,
// every other's plane), ordered per eye by facing, so the tree stays small and shallow and the
// order is still exact along every ray.
TEST(BspFragments, ConvexLeavesKeepClosedMeshesWholeAndInOrder) {
  Soup scene;
  auto add = [&](const Primitive& mesh, const glm::vec3& at, bool inside_out) {
    const auto base = static_cast<std::uint32_t>(scene.positions.size());
    for (const glm::vec3& p : mesh.positions) scene.positions.push_back(p + at);
    for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
      const std::uint32_t a = mesh.indices[3 * t], b = mesh.indices[3 * t + 1], c = mesh.indices[3 * t + 2];
      scene.indices.insert(scene.indices.end(),
                           {base + a, base + (inside_out ? c : b), base + (inside_out ? b : c)});
    }
  };
  const Primitive sphere = make_uv_sphere(2.0f, 24, 12);
  add(sphere, glm::vec3(-6.0f, 0.0f, 0.0f), false);
  add(sphere, glm::vec3(0.0f, 0.0f, 0.0f), false);
  add(sphere, glm::vec3(1.5f, 1.0f, 0.5f), false);  // intersects the previous one
  add(sphere, glm::vec3(6.0f, 0.0f, -3.0f), true);  // inside out
  add(sphere, glm::vec3(0.0f, 5.0f, 4.0f), false);
  add(make_box(glm::vec3(12.0f)), glm::vec3(0.0f), true);  // the room, faces towards the inside
  BspConfig cfg;
  cfg.split_triangles = true;
  const Bsp bsp = Bsp::build(scene.view(), cfg);
  ASSERT_TRUE(bsp.order_exact());
  EXPECT_LT(bsp.nodes().size(), bsp.fragments().size() / 4) << "convex leaves hold many fragments";
  EXPECT_LT(bsp.fragments().size(), 3 * scene.view().triangle_count()) << "room walls get cut";
  expect_exact_fragment_order(scene.view(), cfg, 16, 300 / static_cast<int>(divisor), 91, false);
}

// Only the primitive-level queries read triangle boxes: they equal brute force in split mode too,
// and closest hits through the source triangles equal a brute-force closest hit.
TEST(BspFragments, PrimitiveQueriesStillEqualBruteForce) {
  const Soup soup = random_soup(1500 / divisor, 7, 100.0f, 15.0f);
  BspConfig cfg;
  cfg.split_triangles = true;
  const Bsp bsp = Bsp::build(soup.view(), cfg);
  std::vector<BoxPrimitive> boxes(soup.view().triangle_count());
  for (std::size_t t = 0; t < boxes.size(); ++t) {
    boxes[t].id = static_cast<PrimitiveId>(t);
    for (int k = 0; k < 3; ++k) boxes[t].bounds.expand(soup.view().vertex(t, k));
  }
  cullkit::test::expect_object_queries_match(bsp, boxes, 5, 20);
  QueryScratch scratch;
  const std::vector<int> rank = primitive_ranks(bsp, glm::vec3(3.0f, 1.0f, -2.0f), scratch);
  for (std::size_t t = 0; t < rank.size(); ++t) EXPECT_GE(rank[t], 0) << "each source once";
  const auto rays = cullkit::test::random_rays(soup.bounds(), 300, 8);
  for (const Ray& ray : rays) {
    TriangleIntersector isect{soup.view()};
    const RayHit ours = bsp.closest_hit(ray, isect);
    RayHit brute;
    for (std::size_t t = 0; t < soup.view().triangle_count(); ++t) {
      TriangleIntersector one{soup.view()};
      Ray r = ray;
      r.tmax = brute.t;
      const float th = one(static_cast<PrimitiveId>(t), r);
      if (th >= ray.tmin && th <= r.tmax && th < brute.t) brute = RayHit{static_cast<PrimitiveId>(t), th};
    }
    EXPECT_EQ(ours.t, brute.t);
  }
}

std::vector<glm::vec3> shared_scene_triangles(const std::filesystem::path& data, const char* name,
                                              const char* file) {
  return world_triangles(load_gltf(data / "scenes" / name / file));
}

TEST(BspFragments, OrderIsExactOnASharedScene) {
  CULLKIT_REQUIRE_SHARED_DATA(data);
  // OrientationTest: 524 triangles of arrows and boxes; small enough for brute-force rays.
  const std::vector<glm::vec3> positions =
      shared_scene_triangles(data, "OrientationTest", "OrientationTest.gltf");
  ASSERT_EQ(positions.size(), 3u * 524u);
  std::vector<std::uint32_t> indices(positions.size());
  for (std::size_t i = 0; i < indices.size(); ++i) indices[i] = static_cast<std::uint32_t>(i);
  BspConfig cfg;
  cfg.split_triangles = true;
  expect_exact_fragment_order(TriangleMeshView{positions, indices}, cfg, 12, 300 / static_cast<int>(divisor),
                              77, false);
}

double area(const std::array<glm::vec3, 3>& v) {
  return 0.5 *
         glm::length(glm::cross(glm::dvec3(v[1]) - glm::dvec3(v[0]), glm::dvec3(v[2]) - glm::dvec3(v[0])));
}

// Conservation: per source, fragment areas sum to the triangle's area; every fragment lies in its
// source's plane, inside the triangle, with the source's winding; the fragments of a triangle
// also cover it (a point sampled in the triangle lies in one of them). Tolerances: 1e-5 of the
// scene plus a few float spacings of the world coordinates (fragments are stored in world
// space, so far from the origin their corners are rounded to that grid).
void expect_fragments_tile_sources(const Bsp& bsp, const TriangleMeshView& mesh, std::uint32_t seed) {
  const std::size_t n = mesh.triangle_count();
  std::vector<double> sum(n, 0.0), perimeter(n, 0.0);
  std::vector<std::vector<std::uint32_t>> of(n);
  Aabb box;
  for (const glm::vec3& p : mesh.positions) box.expand(p);
  const double scale = glm::length(glm::dvec3(box.max - box.min));
  const double magnitude = std::max(glm::length(glm::dvec3(box.min)), glm::length(glm::dvec3(box.max)));
  const double ulp = magnitude * std::numeric_limits<float>::epsilon();
  const double dist_tol = 1e-5 * scale + 4.0 * ulp;
  for (std::uint32_t f = 0; f < bsp.fragments().size(); ++f) {
    const BspFragment& frag = bsp.fragments()[f];
    ASSERT_LT(frag.source, n);
    ASSERT_EQ(bsp.references()[f], frag.source);
    const auto src = triangle(mesh, frag.source);
    const glm::dvec3 a(src[0]), b(src[1]), c(src[2]);
    const glm::dvec3 nrm = glm::cross(b - a, c - a);
    const glm::dvec3 unit = glm::normalize(nrm);
    for (const glm::vec3& v : frag.corners) {
      ASSERT_TRUE(is_finite(v));
      EXPECT_LE(std::abs(glm::dot(glm::dvec3(v) - a, unit)), dist_tol)
          << "fragment " << f << " off its plane";
      // Barycentric coordinates of v in the source; slack = distance tolerance / edge scale.
      const glm::dvec3 p(v);
      const double wa = glm::dot(glm::cross(c - b, p - b), nrm) / glm::dot(nrm, nrm);
      const double wb = glm::dot(glm::cross(a - c, p - c), nrm) / glm::dot(nrm, nrm);
      const double wc = 1.0 - wa - wb;
      const double slack = 4.0 * dist_tol / std::sqrt(glm::length(nrm));
      EXPECT_GE(std::min({wa, wb, wc}), -slack) << "fragment " << f << " leaves its source";
    }
    const double fa = area(frag.corners);
    EXPECT_GT(fa, 0.0) << "no zero-area fragment";
    const glm::dvec3 fn = glm::cross(glm::dvec3(frag.corners[1]) - glm::dvec3(frag.corners[0]),
                                     glm::dvec3(frag.corners[2]) - glm::dvec3(frag.corners[0]));
    EXPECT_GT(glm::dot(fn, nrm), 0.0) << "fragment " << f << " keeps the source's winding";
    sum[frag.source] += fa;
    for (std::size_t k = 0; k < 3; ++k) {
      perimeter[frag.source] +=
          glm::length(glm::dvec3(frag.corners[(k + 1) % 3]) - glm::dvec3(frag.corners[k]));
    }
    of[frag.source].push_back(f);
  }
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::size_t cut = 0, samples = 0, uncovered = 0;
  for (std::size_t t = 0; t < n; ++t) {
    const double want = area(triangle(mesh, t));
    EXPECT_NEAR(sum[t], want, 1e-4 * want + 4.0 * ulp * perimeter[t] + 1e-9 * scale * scale)
        << "triangle " << t;
    EXPECT_EQ(bsp.reference_count(static_cast<std::uint32_t>(t)), of[t].size());
    cut += of[t].size() > 1 ? 1 : 0;
    // Coverage: a point inside the triangle lies in (or on the edge of) one of its fragments.
    const auto src = triangle(mesh, t);
    const glm::dvec3 nrm = glm::normalize(
        glm::cross(glm::dvec3(src[1]) - glm::dvec3(src[0]), glm::dvec3(src[2]) - glm::dvec3(src[0])));
    for (int s = 0; s < 4; ++s) {
      double w0 = u(rng), w1 = u(rng);
      if (w0 + w1 > 1.0) {
        w0 = 1.0 - w0;
        w1 = 1.0 - w1;
      }
      const glm::dvec3 p = glm::dvec3(src[0]) + w0 * (glm::dvec3(src[1]) - glm::dvec3(src[0])) +
                           w1 * (glm::dvec3(src[2]) - glm::dvec3(src[0]));
      // Shoot along the normal from just above: some fragment of t must be hit.
      bool covered = false;
      const double lift = 1e-3 * scale + 100.0 * dist_tol;
      for (std::uint32_t f : of[t]) {
        covered |= std::isfinite(ray_triangle(p + nrm * lift, -nrm, bsp.fragments()[f].corners));
      }
      ++samples;
      uncovered += covered ? 0 : 1;
    }
  }
  // Near the origin the fragments meet exactly along their cut edges; far from it the rounded
  // world corners leave cracks of a float spacing, which a few samples may fall into.
  EXPECT_LE(uncovered, ulp > 1e-6 * scale ? samples / 100 : 0u) << "of " << samples << " samples";
  EXPECT_GT(cut, n / 4) << "most triangles of an interpenetrating soup get cut";
}

TEST(BspFragments, FragmentsTileTheirSourceTriangles) {
  const Soup soup = random_soup(600 / divisor, 21);
  BspConfig cfg;
  cfg.split_triangles = true;
  cfg.max_reference_factor = 64.0f;
  const Bsp bsp = Bsp::build(soup.view(), cfg);
  EXPECT_TRUE(bsp.order_exact());
  expect_fragments_tile_sources(bsp, soup.view(), 3);
}

// Painter's render: fragments drawn back to front without a depth test into a small id buffer
// (point-in-triangle at pixel centres) equal a per-pixel brute-force closest hit, except at
// pixels whose ray passes within a tiny distance of a fragment edge (ties there are arbitrary).
TEST(BspFragments, PaintersRenderEqualsClosestHitPerPixel) {
  const Soup soup = random_soup(300, 31);
  BspConfig cfg;
  cfg.split_triangles = true;
  cfg.max_reference_factor = 64.0f;
  const Bsp bsp = Bsp::build(soup.view(), cfg);
  ASSERT_TRUE(bsp.order_exact());
  const auto frags = bsp.fragments();
  const int size = static_cast<int>(64 / (divisor > 1 ? 2 : 1));
  std::size_t compared = 0, differ = 0, covered = 0;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int view = 0; view < 4; ++view) {
    const glm::vec3 eye = glm::vec3(u(rng), u(rng), u(rng)) * 22.0f;
    const glm::vec3 fwd = glm::normalize(-eye);
    const glm::vec3 right = glm::normalize(glm::cross(fwd, glm::vec3(0.0f, 1.0f, 0.0f)));
    const glm::vec3 up = glm::cross(right, fwd);
    auto pixel_ray = [&](int x, int y) {
      const float px = (2.0f * (static_cast<float>(x) + 0.5f) / static_cast<float>(size) - 1.0f);
      const float py = (2.0f * (static_cast<float>(y) + 0.5f) / static_cast<float>(size) - 1.0f);
      return glm::normalize(glm::dvec3(fwd + 0.8f * (px * right + py * up)));
    };
    // Painter: later fragments overwrite earlier ones.
    std::vector<std::int64_t> painted(static_cast<std::size_t>(size * size), -1);
    bsp.back_to_front_fragments(eye, [&](std::uint32_t f) {
      for (int y = 0; y < size; ++y) {
        for (int x = 0; x < size; ++x) {
          if (std::isfinite(ray_triangle(glm::dvec3(eye), pixel_ray(x, y), frags[f].corners)))
            painted[static_cast<std::size_t>(y * size + x)] = frags[f].source;
        }
      }
      return true;
    });
    for (int y = 0; y < size; ++y) {
      for (int x = 0; x < size; ++x) {
        const glm::dvec3 d = pixel_ray(x, y);
        double best = std::numeric_limits<double>::infinity(), second = best;
        std::int64_t id = -1;
        for (std::size_t t = 0; t < soup.view().triangle_count(); ++t) {
          const double th = ray_triangle(glm::dvec3(eye), d, triangle(soup.view(), t));
          if (th < best) {
            second = best;
            best = th;
            id = static_cast<std::int64_t>(t);
          } else if (th < second) {
            second = th;
          }
        }
        // Two surfaces within a hair of each other at this pixel (an intersection line): skip.
        if (std::isfinite(second) && second - best < 1e-3) continue;
        ++compared;
        covered += id >= 0 ? 1 : 0;
        differ += painted[static_cast<std::size_t>(y * size + x)] != id ? 1 : 0;
      }
    }
  }
  EXPECT_GT(covered, compared / 4);
  EXPECT_LE(differ, compared / 1000) << "of " << compared << " pixels";
}

using cullkit::test::build_with_threads;
using cullkit::test::same_bytes;

// Both build passes: the parallel first pass (a budget the tree fits: exact) and the
// level-order second pass (a budget 5 % short of what the first pass needed: some leaves
// inexact, but the budget is spent deep in the tree).
TEST(BspFragments, StructureIsIndependentOfThreadCount) {
  const Soup soup = random_soup(12000 / divisor, 41, 60.0f, 3.0f);
  const double n = static_cast<double>(soup.view().triangle_count());
  BspConfig cfg;
  cfg.split_triangles = true;
  cfg.max_reference_factor = 64.0f;
  const double needed = static_cast<double>(Bsp::build(soup.view(), cfg).fragments().size()) / n;
  for (const double factor : {64.0, 0.95 * needed}) {
    SCOPED_TRACE(factor);
    cfg.max_reference_factor = static_cast<float>(factor);
    const Bsp one = build_with_threads(1, [&] { return Bsp::build(soup.view(), cfg); });
    EXPECT_GT(one.nodes().size(), 500u);
    EXPECT_GT(one.fragments().size(), soup.view().triangle_count());
    EXPECT_EQ(one.order_exact(), factor > needed) << one.inexact_fragments() << " inexact";
    EXPECT_LE(static_cast<double>(one.fragments().size()), factor * n);
    EXPECT_LT(one.inexact_fragments(), one.fragments().size() / 4) << "pass 2 spends the budget deep";
    for (int threads : {2, 8}) {
      SCOPED_TRACE(threads);
      const Bsp many = build_with_threads(threads, [&] { return Bsp::build(soup.view(), cfg); });
      EXPECT_TRUE(same_bytes(one.nodes(), many.nodes())) << "nodes differ";
      EXPECT_TRUE(same_bytes(one.references(), many.references())) << "references differ";
      EXPECT_TRUE(same_bytes(one.fragments(), many.fragments())) << "fragments differ";
      EXPECT_EQ(one.inexact_fragments(), many.inexact_fragments());
    }
  }
}

TEST(BspFragments, BadInput) {
  BspConfig cfg;
  cfg.split_triangles = true;
  const std::vector<glm::vec3> pos = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const std::vector<std::uint32_t> bad_index = {0, 1, 5};
  EXPECT_THROW((void)Bsp::build(TriangleMeshView{pos, bad_index}, cfg), SpatialBuildError);
  const std::vector<std::uint32_t> ragged = {0, 1, 2, 3};
  EXPECT_THROW((void)Bsp::build(TriangleMeshView{pos, ragged}, cfg), SpatialBuildError);
  for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    std::vector<glm::vec3> p = pos;
    p[1].y = bad;
    const std::vector<std::uint32_t> idx = {0, 1, 2};
    EXPECT_THROW((void)Bsp::build(TriangleMeshView{p, idx}, cfg), SpatialBuildError);
  }
  // A NaN or negative plane epsilon is refused (NaN would put every fragment on every plane).
  for (float bad_eps :
       {std::numeric_limits<float>::quiet_NaN(), -1e-5f, std::numeric_limits<float>::infinity()}) {
    BspConfig bad_cfg = cfg;
    bad_cfg.coplanar_epsilon = bad_eps;
    const std::vector<std::uint32_t> idx = {0, 1, 2};
    EXPECT_THROW((void)Bsp::build(TriangleMeshView{pos, idx}, bad_cfg), SpatialBuildError) << bad_eps;
  }
  // Empty mesh: empty tree, nothing reported, trivially exact.
  const Bsp empty = Bsp::build(TriangleMeshView{}, cfg);
  EXPECT_TRUE(empty.splits_triangles());
  EXPECT_TRUE(empty.order_exact());
  EXPECT_TRUE(empty.fragments().empty());
  int calls = 0;
  empty.back_to_front_fragments(glm::vec3(0.0f), [&](std::uint32_t) { return ++calls, true; });
  empty.front_to_back_fragments(glm::vec3(0.0f), [&](std::uint32_t) { return ++calls, true; });
  EXPECT_EQ(calls, 0);
  // Degenerate triangles (a repeated vertex, collinear corners) are skipped; good ones are kept.
  const std::vector<glm::vec3> deg_pos = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}, {0, 0, 1}, {5, 5, 5}};
  const std::vector<std::uint32_t> deg_idx = {0, 1, 2, 0, 0, 3, 0, 3, 4, 5, 5, 5, 1, 3, 4};
  const Bsp deg = Bsp::build(TriangleMeshView{deg_pos, deg_idx}, cfg);
  EXPECT_EQ(deg.size(), 5u);
  EXPECT_EQ(deg.reference_count(0), 0u);
  EXPECT_EQ(deg.reference_count(1), 0u);
  EXPECT_GE(deg.reference_count(2), 1u);
  EXPECT_EQ(deg.reference_count(3), 0u);
  EXPECT_GE(deg.reference_count(4), 1u);
  for (const BspFragment& f : deg.fragments()) EXPECT_TRUE(f.source == 2 || f.source == 4);
  EXPECT_TRUE(deg.order_exact());
  // Only degenerate triangles: a tree without fragments.
  const std::vector<std::uint32_t> all_deg = {0, 1, 2, 5, 5, 5};
  const Bsp none = Bsp::build(TriangleMeshView{deg_pos, all_deg}, cfg);
  EXPECT_TRUE(none.fragments().empty());
  EXPECT_EQ(none.reference_count(0), 0u);
  // The object BSP ignores the flag.
  const auto boxes = cullkit::test::random_boxes(50, 4);
  const Bsp objects = Bsp::build(boxes, cfg);
  EXPECT_FALSE(objects.splits_triangles());
  EXPECT_TRUE(objects.fragments().empty());
  EXPECT_FALSE(objects.order_exact());
  // Coplanar and near-coplanar triangles (within epsilon) are never cut by each other's planes:
  // a stack of triangles in z = 0 and z = 1e-9 stays whole.
  std::vector<glm::vec3> flat;
  std::vector<std::uint32_t> flat_idx;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> xy(-10.0f, 10.0f);
  for (int t = 0; t < 200; ++t) {
    const float z = (t % 2) ? 1e-9f : 0.0f;
    for (int k = 0; k < 3; ++k) {
      flat_idx.push_back(static_cast<std::uint32_t>(flat.size()));
      flat.push_back(glm::vec3(xy(rng), xy(rng), z));
    }
  }
  const Bsp coplanar = Bsp::build(TriangleMeshView{flat, flat_idx}, cfg);
  EXPECT_EQ(coplanar.fragments().size(), 200u) << "nothing cut";
  EXPECT_EQ(coplanar.nodes().size(), 1u) << "one coplanar leaf";
  EXPECT_TRUE(coplanar.order_exact());
  // Far from the origin (1e5): planes relative to the bounds centre keep the fragments precise.
  Soup far = random_soup(200 / divisor + 20, 9);
  for (glm::vec3& p : far.positions) p += glm::vec3(1e5f, -1e5f, 1e5f);
  BspConfig far_cfg = cfg;
  far_cfg.max_reference_factor = 64.0f;
  const Bsp far_bsp = Bsp::build(far.view(), far_cfg);
  EXPECT_TRUE(far_bsp.order_exact());
  for (const BspFragment& f : far_bsp.fragments()) {
    for (const glm::vec3& v : f.corners) ASSERT_TRUE(is_finite(v));
  }
  expect_fragments_tile_sources(far_bsp, far.view(), 4);
  // 1e7 from the origin the world grid is 1 unit: 4-unit triangles are coarse but real and must
  // be kept; no fragment may be flipped, collapsed or NaN after rounding to that grid.
  Soup very_far = random_soup(200 / divisor + 20, 10);
  for (glm::vec3& p : very_far.positions) p += glm::vec3(1e7f, 1e7f, -1e7f);
  const Bsp very_far_bsp = Bsp::build(very_far.view(), far_cfg);
  std::size_t kept = 0, nondegenerate = 0;
  for (std::size_t t = 0; t < very_far.view().triangle_count(); ++t) {
    const auto v = triangle(very_far.view(), t);
    if (glm::length(glm::cross(v[1] - v[0], v[2] - v[0])) > 0.0f) ++nondegenerate;
    kept += very_far_bsp.reference_count(static_cast<std::uint32_t>(t)) > 0 ? 1 : 0;
  }
  EXPECT_GE(kept * 10, nondegenerate * 9) << "far triangles are kept, not dropped as slivers";
  for (const BspFragment& f : very_far_bsp.fragments()) {
    for (const glm::vec3& v : f.corners) ASSERT_TRUE(is_finite(v));
    const auto src = triangle(very_far.view(), f.source);
    const glm::dvec3 sn =
        glm::cross(glm::dvec3(src[1]) - glm::dvec3(src[0]), glm::dvec3(src[2]) - glm::dvec3(src[0]));
    const glm::dvec3 fn = glm::cross(glm::dvec3(f.corners[1]) - glm::dvec3(f.corners[0]),
                                     glm::dvec3(f.corners[2]) - glm::dvec3(f.corners[0]));
    EXPECT_GT(glm::dot(sn, fn), 0.0) << "fragment of " << f.source << " flipped or collapsed";
  }
}

// Limits: a depth limit or a budget too small to cut stops splitting with non-coplanar fragments
// in a leaf; order_exact() turns false, those fragments are flagged, the order is still exact for
// every pair with an exact fragment, and flagged pairs really do come out of order somewhere.
TEST(BspFragments, LimitsAreReportedAndOnlyFlaggedFragmentsMayBeOutOfOrder) {
  const Soup soup = random_soup(400 / divisor + 20, 51);
  for (int limit = 0; limit < 2; ++limit) {
    SCOPED_TRACE(limit == 0 ? "depth" : "budget");
    BspConfig cfg;
    cfg.split_triangles = true;
    if (limit == 0) {
      cfg.max_depth = 4;
      cfg.max_reference_factor = 64.0f;
    } else {
      cfg.max_reference_factor = 1.0f;  // no room for a single extra fragment
    }
    const Bsp bsp = Bsp::build(soup.view(), cfg);
    EXPECT_FALSE(bsp.order_exact());
    EXPECT_GT(bsp.inexact_fragments(), 0u);
    std::size_t flagged = 0;
    for (const BspFragment& f : bsp.fragments()) flagged += f.exact == 0 ? 1 : 0;
    EXPECT_EQ(flagged, bsp.inexact_fragments());
    if (limit == 1) {
      EXPECT_EQ(bsp.fragments().size(), soup.view().triangle_count()) << "budget 1x: nothing cut";
    } else {
      EXPECT_LE(bsp.stats().max_depth, 4u);
    }
    // Leaf of every fragment, to know which flagged pairs share a leaf.
    std::vector<std::uint32_t> leaf_of(bsp.fragments().size(), BspNode::none);
    for (std::uint32_t n = 0; n < bsp.nodes().size(); ++n) {
      const BspNode& node = bsp.nodes()[n];
      for (std::uint32_t r = node.first; r < node.first + node.count; ++r) {
        leaf_of[r] = n;
        if (!node.leaf()) {
          EXPECT_EQ(bsp.fragments()[r].exact, 1u) << "node-own fragments are coplanar";
        }
      }
    }
    const auto frags = bsp.fragments();
    OrderCheck check;
    const double tol = 1e-4 * glm::length(soup.bounds().max - soup.bounds().min);
    for_random_views(
        bsp, soup.bounds(), 6, 150 / static_cast<int>(divisor), 60,
        [&](const glm::vec3&, const glm::dvec3& o, const glm::dvec3& d, const FragmentRanks& ranks) {
          const auto hits = ray_hits(o, d, frags.size(), [&](std::size_t i) { return frags[i].corners; });
          check_pairs(
              hits, ranks.btf, ranks.ftb, tol,
              [&](std::uint32_t a, std::uint32_t b) {
                return frags[a].exact == 0 && frags[b].exact == 0 && leaf_of[a] == leaf_of[b];
              },
              check);
        });
    EXPECT_EQ(check.violations_outside_allowed, 0u) << "of " << check.violations << " violations";
    EXPECT_GT(check.violations, 0u) << "a stopped leaf of interpenetrating triangles is out of order";
  }
  // The same soup without limits is exact.
  BspConfig full;
  full.split_triangles = true;
  full.max_reference_factor = 64.0f;
  EXPECT_TRUE(Bsp::build(soup.view(), full).order_exact());
}

}  // namespace
