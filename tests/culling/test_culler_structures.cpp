// Frustum culling through every spatial structure (loose octree, loose quadtree, KD-tree, BSP,
// BVH) against the flat brute-force pass and an independent clip-space point test, on generated
// city / scatter / rooms scenes with random perspective and orthographic views: a structure may
// keep more than the flat pass but never culls an object the flat pass keeps, never culls an
// object with a point inside the view volume, and reports each survivor once. Also: multi-view
// traversal equals single views, and scratch does not grow after the first frame.
#include <cullkit/culling/culler.hpp>
#include <cullkit/raster/camera.hpp>
#include <cullkit/scene/open_scene.hpp>

#include <gtest/gtest.h>
#include <test_data.hpp>

#include "box_in_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#if defined(CULLKIT_CLI_PATH)
#include <sys/wait.h>
#endif

namespace cullkit {
namespace {

constexpr CullStructure spatial_structures[] = {CullStructure::octree, CullStructure::quadtree,
                                                CullStructure::kdtree, CullStructure::bsp,
                                                CullStructure::bvh};

// Random view over a scene box: eye inside the (slightly grown) box, random direction, random
// field of view and far distance; every fourth view orthographic.
View random_view(std::mt19937& rng, const Aabb& bounds, int index) {
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  const glm::vec3 ext = bounds.max - bounds.min;
  const glm::vec3 eye = bounds.min - 0.1f * ext + glm::vec3(u01(rng), u01(rng), u01(rng)) * 1.2f * ext;
  glm::vec3 dir(u01(rng) * 2 - 1, u01(rng) * 1.4f - 0.9f, u01(rng) * 2 - 1);
  if (glm::length(dir) < 1e-3f) dir = glm::vec3(0, 0, -1);
  dir = glm::normalize(dir);
  const glm::vec3 up = std::fabs(dir.y) > 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
  const float diag = glm::length(ext) + 1.0f;
  const float far = diag * (0.1f + u01(rng));
  glm::mat4 proj;
  if (index % 4 == 3) {
    const float half = diag * (0.02f + 0.2f * u01(rng));
    proj = orthographic_matrix(-half * 1.3f, half * 1.3f, -half, half, 0.1f, far);
  } else {
    proj = perspective_matrix(0.3f + 1.5f * u01(rng), 4.0f / 3.0f, 0.05f + u01(rng), far);
  }
  View v = make_view(look_at_matrix(eye, eye + dir, up), proj, 64, 48);
  v.eye = eye;
  return v;
}

struct SceneCase {
  const char* spec;
  int views;
};

std::vector<SceneCase> scene_cases() {
  const int d = test::sanitizer_divisor();
  return {{"gen:city:n=4000,seed=11", 60 / d},
          {"gen:scatter:n=6000,seed=5", 60 / d},
          {"gen:scatter:n=6000,seed=6,clustered=1", 40 / d},
          {"gen:rooms:n=3000,seed=2", 60 / d}};
}

TEST(CullerStructures, NeverCullsWhatFlatOrBruteForceKeeps) {
  for (const SceneCase& sc : scene_cases()) {
    const Scene scene = open_scene(sc.spec);
    CullerConfig flat_cfg;
    flat_cfg.structure = CullStructure::flat;
    flat_cfg.simd = SimdLevel::scalar;
    // Object-level results only: with clusters, an object whose box meets the frustum may still be
    // culled because all its (tighter) cluster boxes miss it, which the box reference cannot see.
    flat_cfg.clusters.enabled = false;
    const Culler flat = Culler::build(scene, flat_cfg);
    CullContext flat_ctx = flat.make_context();
    const std::size_t n = flat.object_count();
    ASSERT_GT(n, 100u) << sc.spec;
    const Aabb bounds = compute_stats(scene).bounds;

    std::vector<Culler> cullers;
    std::vector<CullContext> contexts;
    for (CullStructure st : spatial_structures) {
      CullerConfig cfg;
      cfg.structure = st;
      cfg.clusters.enabled = false;
      cullers.push_back(Culler::build(scene, cfg));
      contexts.push_back(cullers.back().make_context());
      ASSERT_EQ(cullers.back().object_count(), n);
    }

    std::mt19937 rng(1234);
    std::vector<CullReason> ref(n), got(n);
    std::size_t ref_visible_total = 0;
    std::vector<std::size_t> extra(cullers.size(), 0);
    for (int v = 0; v < sc.views; ++v) {
      const View view = random_view(rng, bounds, v);
      ASSERT_EQ(flat.cull(view, flat_ctx, {ref, {}}), CullStatus::ok);
      std::vector<char> must_see(n, 0);
      for (std::uint32_t o = 0; o < n; ++o) {
        must_see[o] = test::box_definitely_visible(view, flat.object_bounds(o)) ? 1 : 0;
        // The brute-force reference itself is conservative.
        if (must_see[o]) {
          const Aabb& b = flat.object_bounds(o);
          ASSERT_EQ(ref[o], CullReason::visible)
              << sc.spec << " view " << v << " object " << o << " box (" << b.min.x << " " << b.min.y << " "
              << b.min.z << ") (" << b.max.x << " " << b.max.y << " " << b.max.z << ") eye " << view.eye.x
              << " " << view.eye.y << " " << view.eye.z;
        }
        ref_visible_total += ref[o] == CullReason::visible;
      }
      for (std::size_t s = 0; s < cullers.size(); ++s) {
        CullStats stats;
        ASSERT_EQ(cullers[s].cull(view, contexts[s], {got, {}}, &stats), CullStatus::ok);
        const char* name = to_string(spatial_structures[s]);
        std::size_t visible = 0;
        for (std::uint32_t o = 0; o < n; ++o) {
          const bool kept = got[o] == CullReason::visible;
          visible += kept;
          if (!kept) {
            ASSERT_NE(ref[o], CullReason::visible)
                << name << " culls an object the flat pass keeps: " << sc.spec << " view " << v << " object "
                << o;
            ASSERT_FALSE(must_see[o])
                << name << " culls an object with a point in the view volume: " << sc.spec << " view " << v
                << " object " << o;
          } else if (ref[o] != CullReason::visible) {
            ++extra[s];
          }
        }
        // Each survivor reported exactly once (the KD-tree/BSP mailbox works).
        EXPECT_EQ(stats.objects_visible, visible) << name << " " << sc.spec << " view " << v;
        EXPECT_GT(stats.nodes_visited, 0u) << name;
      }
    }
    EXPECT_GT(ref_visible_total, 0u) << sc.spec << ": views see nothing, the test would be vacuous";
    // Same planes, same box test, node bounds containing the object boxes: in practice the sets
    // are equal; allow a sliver of extra survivors from rounding in the masked plane tests.
    for (std::size_t s = 0; s < cullers.size(); ++s) {
      EXPECT_LE(extra[s], ref_visible_total / 100 + 5) << to_string(spatial_structures[s]) << " " << sc.spec;
    }
  }
}

TEST(CullerStructures, MultiViewEqualsSingleViews) {
  const Scene scene = open_scene("gen:scatter:n=3000,seed=9");
  const Aabb bounds = compute_stats(scene).bounds;
  for (CullStructure st : spatial_structures) {
    CullerConfig cfg;
    cfg.structure = st;
    const Culler c = Culler::build(scene, cfg);
    CullContext ctx = c.make_context();
    const std::size_t n = c.object_count();
    std::mt19937 rng(77);
    for (int round = 0; round < 8; ++round) {
      std::vector<View> views;
      for (int v = 0; v < Culler::max_views; ++v) views.push_back(random_view(rng, bounds, v));
      std::vector<std::vector<CullReason>> multi(views.size(), std::vector<CullReason>(n)),
          single(views.size(), std::vector<CullReason>(n));
      std::vector<CullOutputs> outs;
      for (auto& m : multi) outs.push_back({m, {}});
      ASSERT_EQ(c.cull_views(views, ctx, outs), CullStatus::ok);
      for (std::size_t v = 0; v < views.size(); ++v) {
        CullContext solo = c.make_context();
        ASSERT_EQ(c.cull(views[v], solo, {single[v], {}}), CullStatus::ok);
        EXPECT_EQ(multi[v], single[v]) << to_string(st) << " round " << round << " view " << v;
      }
    }
  }
}

TEST(CullerStructures, EdgeCasesAndNoScratchGrowth) {
  // Empty scene: builds and culls nothing.
  for (CullStructure st : spatial_structures) {
    CullerConfig cfg;
    cfg.structure = st;
    cfg.stages = CullStage::all;
    const Scene empty;
    const Culler c = Culler::build(empty, cfg);
    CullContext ctx = c.make_context();
    std::mt19937 rng(3);
    CullStats stats;
    ASSERT_EQ(c.cull(random_view(rng, Aabb{glm::vec3(-1), glm::vec3(1)}, 0), ctx, {}, &stats),
              CullStatus::ok);
    EXPECT_EQ(stats.objects_visible, 0u) << to_string(st);
  }
  const Scene scene = open_scene("gen:rooms:n=400,seed=3");
  const Aabb bounds = compute_stats(scene).bounds;
  for (CullStructure st : spatial_structures) {
    for (std::uint32_t leaf : {1u, 8u, 64u}) {
      CullerConfig cfg;
      cfg.structure = st;
      cfg.stages = CullStage::all;
      cfg.leaf_size = leaf;
      const Culler c = Culler::build(scene, cfg);
      CullContext ctx = c.make_context();
      std::vector<CullReason> out(c.object_count()), clusters(c.cluster_count());
      std::mt19937 rng(5);
      ASSERT_EQ(c.cull(random_view(rng, bounds, 0), ctx, {out, clusters}), CullStatus::ok);
      const std::size_t after_first = ctx.capacity_bytes();
      for (int f = 1; f < 30; ++f) {
        ASSERT_EQ(c.cull(random_view(rng, bounds, f), ctx, {out, clusters}), CullStatus::ok);
        EXPECT_EQ(ctx.capacity_bytes(), after_first) << to_string(st) << " leaf " << leaf << " frame " << f;
      }
    }
  }
}

// The single-view BVH path emits fully-inside subtrees as ranges and counts kept triangles from a
// prefix sum: its counters must agree with the per-object output, in the scalar and SIMD kernels,
// and it must keep exactly what the generic multi-view traversal keeps.
TEST(CullerStructures, BvhFastPathCountersMatchOutputs) {
  const Scene scene = open_scene("gen:city:n=5000,seed=4");
  const Aabb bounds = compute_stats(scene).bounds;
  for (SimdLevel simd : {SimdLevel::scalar, SimdLevel::best}) {
    CullerConfig cfg;
    cfg.structure = CullStructure::bvh;
    cfg.clusters.enabled = false;
    cfg.simd = simd;
    const Culler c = Culler::build(scene, cfg);
    CullContext ctx = c.make_context(), pair_ctx = c.make_context();
    const std::size_t n = c.object_count();
    std::uint64_t total_tris = 0;
    for (std::uint32_t o = 0; o < n; ++o) total_tris += c.object_triangles(o);
    std::vector<CullReason> out(n), pair0(n), pair1(n);
    std::mt19937 rng(99);
    std::uint64_t inside_nodes = 0;
    for (int v = 0; v < 40; ++v) {
      const View view = random_view(rng, bounds, v);
      CullStats st;
      ASSERT_EQ(c.cull(view, ctx, {out, {}}, &st), CullStatus::ok);
      std::uint64_t visible = 0, tris = 0;
      for (std::uint32_t o = 0; o < n; ++o) {
        if (out[o] != CullReason::visible) continue;
        ++visible;
        tris += c.object_triangles(o);
      }
      EXPECT_EQ(st.objects_visible, visible) << "view " << v;
      EXPECT_EQ(st.triangles_visible, tris) << "view " << v;
      EXPECT_EQ(st.frustum.triangles_culled, total_tris - tris) << "view " << v;
      inside_nodes += st.nodes_inside;
      // Two views take the generic visitor traversal.
      const CullOutputs outs[2] = {{pair0, {}}, {pair1, {}}};
      const View views[2] = {view, view};
      ASSERT_EQ(c.cull_views(views, pair_ctx, outs), CullStatus::ok);
      EXPECT_EQ(pair0, out) << "view " << v;
    }
    EXPECT_GT(inside_nodes, 0u) << "no fully-inside subtree: the range path is untested";
  }
}

// The read-only inspection accessors the CLI visualisation draws: structure nodes with depths,
// structure/culler sizes, and the occluders of the last occlusion run.
TEST(CullerStructures, InspectionAccessors) {
  const Scene scene = open_scene("gen:city:n=3000,seed=8");
  for (CullStructure st :
       {CullStructure::bvh, CullStructure::octree, CullStructure::quadtree, CullStructure::kdtree,
        CullStructure::bsp, CullStructure::graph, CullStructure::flat}) {
    CullerConfig cfg;
    cfg.structure = st;
    cfg.stages = CullStage::frustum | CullStage::occlusion;
    const Culler c = Culler::build(scene, cfg);
    const char* name = to_string(st);
    EXPECT_GT(c.structure_bytes(), 0u) << name;
    EXPECT_GT(c.memory_bytes(), c.structure_bytes()) << name;
    std::vector<StructureNode> all, shallow;
    c.structure_nodes(64, all);
    c.structure_nodes(1, shallow);
    if (st == CullStructure::flat) {
      EXPECT_TRUE(all.empty());
    } else {
      ASSERT_FALSE(all.empty()) << name;
      EXPECT_LT(shallow.size(), all.size()) << name;
      std::size_t roots = 0;
      std::uint32_t deepest = 0;
      for (const StructureNode& n : shallow) EXPECT_LE(n.depth, 1u) << name;
      for (const StructureNode& n : all) {
        roots += n.depth == 0;
        deepest = std::max(deepest, n.depth);
      }
      EXPECT_GE(roots, 1u) << name;
      EXPECT_GE(deepest, 2u) << name;
      if (st != CullStructure::graph && st != CullStructure::kdtree && st != CullStructure::bsp) {
        // One root whose box holds every indexed object (KD-tree/BSP keep huge objects aside).
        EXPECT_EQ(roots, 1u) << name;
        const Aabb& root = all.front().box;
        for (std::uint32_t o = 0; o < c.object_count(); ++o) {
          const Aabb& b = c.object_bounds(o);
          if (b.empty()) continue;
          ASSERT_TRUE(glm::all(glm::lessThanEqual(root.min, b.min)) &&
                      glm::all(glm::lessThanEqual(b.max, root.max)))
              << name << " object " << o << " outside the root box";
        }
      }
    }
    // Occluders: ids in range, distinct, and as many as the counter says.
    CullContext ctx = c.make_context();
    std::vector<CullReason> out(c.object_count()), clusters(c.cluster_count());
    const Aabb bounds = compute_stats(scene).bounds;
    std::mt19937 rng(21);
    std::uint64_t drawn_total = 0;
    for (int v = 0; v < 12; ++v) {
      CullStats stats;
      ASSERT_EQ(c.cull(random_view(rng, bounds, v), ctx, {out, clusters}, &stats), CullStatus::ok);
      const auto objs = ctx.occluder_objects();
      const auto ks = ctx.occluder_clusters();
      EXPECT_EQ(objs.size() + ks.size(), stats.occluders_drawn) << name << " view " << v;
      std::vector<std::uint32_t> sorted(objs.begin(), objs.end());
      std::sort(sorted.begin(), sorted.end());
      EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end())
          << name << " duplicate occluder";
      for (std::uint32_t o : objs) EXPECT_LT(o, c.object_count());
      for (std::uint32_t k : ks) EXPECT_LT(k, c.cluster_count());
      drawn_total += objs.size();
    }
    EXPECT_GT(drawn_total, 0u) << name << ": no view drew an occluder";
  }
}

#if defined(CULLKIT_CLI_PATH)
TEST(CullerStructures, CliValidateEveryStructure) {
  for (const char* st : {"octree", "quadtree", "kdtree", "bsp"}) {
    const std::string cmd =
        std::string(CULLKIT_CLI_PATH) +
        " validate gen:city:n=200,seed=3 --views 3 --size 64x48 --cull frustum --structure " + st +
        " > /dev/null 2>&1";
    const int rc = std::system(cmd.c_str());
    ASSERT_NE(rc, -1);
    EXPECT_EQ(WEXITSTATUS(rc), 0) << st;
  }
}
#endif

}  // namespace
}  // namespace cullkit
