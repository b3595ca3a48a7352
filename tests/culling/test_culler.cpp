// Culler pipeline: edge cases (empty scene, one object, camera inside an object, axis-aligned
// views, bad input), multi-view equality, status codes, and no growth of scratch after frame 1.
#include <cullkit/culling/culler.hpp>
#include <cullkit/raster/camera.hpp>
#include <cullkit/scene/mesh_generators.hpp>
#include <cullkit/scene/open_scene.hpp>

#include <gtest/gtest.h>

#include "look_view.hpp"
#include "test_scenes.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace cullkit {
namespace {

View view_at(const glm::vec3& eye, const glm::vec3& dir, int w = 64, int h = 48) {
  return look_view(eye, dir, w, h, 500.0f);
}

Scene one_box_scene() {
  Scene s;
  Mesh m;
  m.primitives.push_back(make_box(glm::vec3(1.0f)));
  const std::int32_t mi = s.add_mesh(std::move(m));
  (void)s.graph.add_node(invalid_node, "box", LocalTransform{}, mi);
  s.graph.update_all();
  return s;
}

constexpr CullStructure every_structure[] = {
    CullStructure::flat,   CullStructure::graph, CullStructure::octree, CullStructure::quadtree,
    CullStructure::kdtree, CullStructure::bsp,   CullStructure::bvh};

TEST(Culler, EmptySceneEveryStructure) {
  const Scene scene;
  for (const CullStructure st : every_structure) {
    CullerConfig cfg;
    cfg.structure = st;
    cfg.stages = CullStage::all;
    const Culler c = Culler::build(scene, cfg);
    CullContext ctx = c.make_context();
    EXPECT_EQ(c.object_count(), 0u);
    CullStats stats;
    EXPECT_EQ(c.cull(view_at(glm::vec3(0), glm::vec3(0, 0, -1)), ctx, {}, &stats), CullStatus::ok);
    EXPECT_EQ(stats.objects_visible, 0u);
  }
}

TEST(Culler, OneObjectInFrontBehindAndInside) {
  const Scene scene = one_box_scene();
  for (const CullStructure st : every_structure) {
    CullerConfig cfg;
    cfg.structure = st;
    cfg.stages = CullStage::all;
    const Culler c = Culler::build(scene, cfg);
    CullContext ctx = c.make_context();
    std::vector<CullReason> out(1);
    ASSERT_EQ(c.cull(view_at(glm::vec3(0, 0, 5), glm::vec3(0, 0, -1)), ctx, {out, {}}), CullStatus::ok);
    EXPECT_EQ(out[0], CullReason::visible);
    ASSERT_EQ(c.cull(view_at(glm::vec3(0, 0, 5), glm::vec3(0, 0, 1)), ctx, {out, {}}), CullStatus::ok);
    EXPECT_EQ(out[0], CullReason::frustum);
    // Camera inside the object, looking straight down each axis: never culled.
    for (const glm::vec3 d :
         {glm::vec3(1, 0, 0), glm::vec3(0, -1, 0), glm::vec3(0, 0, 1), glm::vec3(0, 1, 0)}) {
      ASSERT_EQ(c.cull(view_at(glm::vec3(0.2f, 0.1f, 0.0f), d), ctx, {out, {}}), CullStatus::ok);
      EXPECT_EQ(out[0], CullReason::visible);
    }
  }
}

TEST(Culler, StatusCodes) {
  const Scene scene = one_box_scene();
  const Culler c = Culler::build(scene, CullerConfig{});
  CullContext ctx = c.make_context();
  std::vector<CullReason> out(1);
  View bad = view_at(glm::vec3(0, 0, 5), glm::vec3(0, 0, -1));
  bad.view_projection[1][1] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(c.cull(bad, ctx, {out, {}}), CullStatus::invalid_view);
  EXPECT_EQ(c.cull(view_at(glm::vec3(0, 0, 5), glm::vec3(0, 0, -1)), ctx, {{}, {}}),
            CullStatus::output_too_small);
  const Culler other = Culler::build(scene, CullerConfig{});
  EXPECT_EQ(other.cull(view_at(glm::vec3(0, 0, 5), glm::vec3(0, 0, -1)), ctx, {out, {}}),
            CullStatus::context_mismatch);
  std::vector<View> many(5, view_at(glm::vec3(0, 0, 5), glm::vec3(0, 0, -1)));
  std::vector<CullOutputs> outs(5, CullOutputs{out, {}});
  EXPECT_EQ(c.cull_views(many, ctx, outs), CullStatus::too_many_views);
  CullerConfig badcfg;
  badcfg.occlusion.width = 4;
  EXPECT_THROW((void)Culler::build(scene, badcfg), std::invalid_argument);
  badcfg = CullerConfig{};
  badcfg.clusters.max_triangles = 1000;
  EXPECT_THROW((void)Culler::build(scene, badcfg), std::invalid_argument);
  badcfg = CullerConfig{};
  badcfg.occlusion.designated_occluders = {7};
  EXPECT_THROW((void)Culler::build(scene, badcfg), std::invalid_argument);
  badcfg = CullerConfig{};
  badcfg.occlusion.min_occluder_pixels_per_triangle = std::nanf("");
  EXPECT_THROW((void)Culler::build(scene, badcfg), std::invalid_argument);
  badcfg = CullerConfig{};
  badcfg.occlusion.min_occluder_area = -1.0f;
  EXPECT_THROW((void)Culler::build(scene, badcfg), std::invalid_argument);
  badcfg = CullerConfig{};
  badcfg.occlusion.futile_fraction = std::nanf("");
  EXPECT_THROW((void)Culler::build(scene, badcfg), std::invalid_argument);
  badcfg = CullerConfig{};
  badcfg.occlusion.reprobe_degrees = std::nanf("");
  EXPECT_THROW((void)Culler::build(scene, badcfg), std::invalid_argument);
  badcfg = CullerConfig{};
  badcfg.occlusion.max_rest_doublings = 17;
  EXPECT_THROW((void)Culler::build(scene, badcfg), std::invalid_argument);
  badcfg = CullerConfig{};
  badcfg.occlusion.union_pixels_per_triangle = std::numeric_limits<float>::infinity();
  EXPECT_THROW((void)Culler::build(scene, badcfg), std::invalid_argument);
}

TEST(Culler, MultiViewEqualsSingleViews) {
  const Scene scene = open_scene("gen:city:n=3000,seed=4");
  for (const CullStructure st : every_structure) {
    CullerConfig cfg;
    cfg.structure = st;
    cfg.stages = CullStage::frustum | CullStage::occlusion;
    // Hierarchical occludee tests run for single-view cull() on the trees only;
    // cull_views() with several views tests every survivor on its own, so the two agree with it off.
    cfg.occlusion.hierarchical = false;
    const Culler c = Culler::build(scene, cfg);
    CullContext ctx = c.make_context();
    const std::size_t n = c.object_count();
    const glm::vec3 centre = compute_stats(scene).bounds.center();
    std::vector<View> views = {view_at(centre + glm::vec3(0, 30, 0), glm::vec3(1, -0.2f, 0)),
                               view_at(centre + glm::vec3(0, 80, 0), glm::vec3(0, -1, 0)),
                               view_at(centre, glm::vec3(0, 0, 1)), view_at(centre, glm::vec3(-1, 0, 0.3f))};
    std::vector<std::vector<CullReason>> multi(4, std::vector<CullReason>(n)),
        single(4, std::vector<CullReason>(n));
    std::vector<CullOutputs> outs;
    for (auto& m : multi) outs.push_back({m, {}});
    ASSERT_EQ(c.cull_views(views, ctx, outs), CullStatus::ok);
    for (int v = 0; v < 4; ++v) {
      CullContext solo = c.make_context();
      ASSERT_EQ(c.cull(views[v], solo, {single[v], {}}), CullStatus::ok);
      EXPECT_EQ(multi[v], single[v]) << to_string(st) << " view " << v;
    }
  }
}

TEST(Culler, OccludersMustPayForThemselves) {
  // Looking straight down on a city little is hidden, so with no free allowance and one hidden
  // unit required per occluder triangle the stage draws far fewer occluder triangles than
  // without the limit.
  const Scene scene = open_scene("gen:city:n=3000,seed=4");
  const glm::vec3 centre = compute_stats(scene).bounds.center();
  const View view = view_at(centre + glm::vec3(0, 150, 0), glm::vec3(0.01f, -1, 0), 320, 180);
  const auto run = [&](std::uint32_t free_triangles, std::uint32_t per_hidden, CullStats& st) {
    CullerConfig cfg;
    cfg.stages = CullStage::frustum | CullStage::occlusion;
    cfg.occlusion.occluder_free_triangles = free_triangles;
    cfg.occlusion.occluder_triangles_per_hidden = per_hidden;
    const Culler c = Culler::build(scene, cfg);
    CullContext ctx = c.make_context();
    std::vector<CullReason> out(c.object_count());
    EXPECT_EQ(c.cull(view, ctx, {out, {}}, &st), CullStatus::ok);
    return out;
  };
  CullStats limited, unlimited;
  const std::vector<CullReason> a = run(0, 1, limited);
  const std::vector<CullReason> b = run(0, 0, unlimited);
  EXPECT_GT(unlimited.occluder_triangles, 0u);
  EXPECT_LT(limited.occluder_triangles, unlimited.occluder_triangles);
  EXPECT_LT(2 * limited.occluder_triangles, unlimited.occluder_triangles);
  EXPECT_EQ(a.size(), b.size());
}

TEST(Culler, OneLargeOccluderCannotOverrunTheFreeAllowance) {
  // A single unclustered sphere of 2048 triangles, seen from outside and from right at its
  // surface (its box crossing the near plane): with nothing hidden yet, a unit larger than the
  // free allowance is not drawn (the allowance bounds a frame's unpaid drawing), near plane or
  // not; with a larger allowance it is.
  Scene scene;
  Mesh m;
  m.primitives.push_back(make_uv_sphere(1.0f, 64, 16));
  const std::uint32_t sphere_triangles = m.primitives[0].triangle_count();
  const std::int32_t mi = scene.add_mesh(std::move(m));
  (void)scene.graph.add_node(invalid_node, "sphere", LocalTransform{}, mi);
  scene.graph.update_all();
  for (const glm::vec3 eye : {glm::vec3(0, 0, 4), glm::vec3(0, 0, 1.05f)}) {
    for (const std::uint32_t allowance : {sphere_triangles / 2, 2 * sphere_triangles}) {
      CullerConfig cfg;
      cfg.stages = CullStage::frustum | CullStage::occlusion;
      cfg.clusters.enabled = false;
      cfg.occlusion.min_occluder_area = 0.0f;
      cfg.occlusion.min_occluder_pixels_per_triangle = 0.0f;
      cfg.occlusion.occluder_free_triangles = allowance;
      cfg.occlusion.occluder_free_triangles_per_unit = 0;  // one unit: the allowance alone
      const Culler c = Culler::build(scene, cfg);
      CullContext ctx = c.make_context();
      std::vector<CullReason> out(c.object_count());
      CullStats st;
      ASSERT_EQ(c.cull(view_at(eye, glm::vec3(0, 0, -1), 256, 128), ctx, {out, {}}, &st), CullStatus::ok);
      EXPECT_EQ(out[0], CullReason::visible);
      EXPECT_EQ(st.occluder_triangles, allowance < sphere_triangles ? 0u : sphere_triangles)
          << "eye z " << eye.z << ", allowance " << allowance;
    }
  }
}

TEST(Culler, NoScratchGrowthAfterFirstFrame) {
  const Scene scene = open_scene("gen:rooms:n=400,seed=3");
  CullerConfig cfg;
  cfg.structure = CullStructure::bvh;
  cfg.stages = CullStage::all;
  cfg.occlusion.use_previous_visible = true;
  const Culler c = Culler::build(scene, cfg);
  CullContext ctx = c.make_context();
  std::vector<CullReason> out(c.object_count()), clusters(c.cluster_count());
  const glm::vec3 centre = compute_stats(scene).bounds.center();
  ASSERT_EQ(c.cull(view_at(centre + glm::vec3(0.3f, 0, 0.2f), glm::vec3(1, 0, 0)), ctx, {out, clusters}),
            CullStatus::ok);
  const std::size_t after_first = ctx.capacity_bytes();
  for (int f = 0; f < 50; ++f) {
    const float a = 0.37f * static_cast<float>(f);
    CullStats stats;
    ASSERT_EQ(c.cull(view_at(centre + glm::vec3(std::cos(a) * 3.0f, 0.0f, std::sin(a) * 3.0f),
                             glm::vec3(std::sin(a), -0.05f, std::cos(a))),
                     ctx, {out, clusters}, &stats),
              CullStatus::ok);
    EXPECT_EQ(ctx.capacity_bytes(), after_first) << "frame " << f;
  }
}

}  // namespace
}  // namespace cullkit

namespace cullkit {
namespace {

TEST(Culler, DenseMeshesOccludeByUnionCoverage) {
  // A clustered sphere of 16k triangles of under a pixel each hides small boxes behind it only
  // by union coverage (no triangle with its neighbours encloses a buffer pixel).
  const glm::vec3 behind[] = {
      {0.0f, 0.0f, -2.5f}, {0.25f, 0.2f, -2.0f}, {-0.3f, 0.1f, -3.0f}, {0.1f, -0.3f, -2.2f}};
  const Scene scene = test::mesh_and_boxes(make_uv_sphere(1.0f, 128, 64), 0.1f, behind);
  for (const bool union_coverage : {false, true}) {
    CullerConfig cfg;
    cfg.stages = CullStage::frustum | CullStage::occlusion;
    cfg.occlusion.union_coverage = union_coverage;
    cfg.occlusion.inner_boxes = false;  // the sphere's inner box would hide the boxes too
    const Culler c = Culler::build(scene, cfg);
    CullContext ctx = c.make_context();
    std::vector<CullReason> out(c.object_count());
    CullStats st;
    ASSERT_EQ(c.cull(view_at(glm::vec3(0, 0, 6), glm::vec3(0, 0, -1), 640, 360), ctx, {out, {}}, &st),
              CullStatus::ok);
    EXPECT_EQ(out[0], CullReason::visible);
    for (std::size_t o = 1; o < out.size(); ++o) {
      EXPECT_EQ(out[o], union_coverage ? CullReason::occlusion : CullReason::visible)
          << "box " << o << ", union coverage " << union_coverage;
    }
  }
}

TEST(Culler, DenseMeshesAreDrawnWholeOrNotAtAll) {
  // Clustered spheres of 16k triangles, near enough that their clusters are large enough to be
  // drawn one by one. A union draw is charged a quarter of its triangles (4032): it fits a free
  // allowance of 5000, not one of 1000.
  // - One sphere, allowance 5000: drawn whole, with or without union_whole_only.
  // - One sphere, allowance 1000: no frame could draw it whole, so union coverage leaves it to
  //   its clusters, drawn one by one within the allowance either way (a level exported as one
  //   mesh still occludes).
  // - Two spheres, allowance 5000: the nearer is drawn whole; the farther's union no longer pays.
  //   With union_whole_only none of its clusters are drawn; without, some are.
  // A frame that hides nothing stays within its allowance throughout.
  const glm::vec3 behind[] = {{0.0f, 0.0f, -2.5f}, {0.25f, 0.2f, -2.0f}};
  const Primitive sphere = make_uv_sphere(1.0f, 128, 64);
  const std::uint64_t sphere_triangles = sphere.triangle_count();
  ASSERT_TRUE(sphere_triangles > 4 * 1000u && sphere_triangles <= 4 * 5000u);  // union charge: a quarter
  const Scene one = test::mesh_and_boxes(sphere, 0.1f, behind);
  Scene two = test::mesh_and_boxes(sphere, 0.1f, behind);
  LocalTransform aside;
  aside.translation = glm::vec3(2.6f, 0.0f, -0.5f);  // beside the first, farther from the eye
  (void)two.graph.add_node(invalid_node, "second sphere", aside, 0);
  two.graph.update_all();
  for (const bool whole_only : {true, false}) {
    for (const int kind : {0, 1, 2}) {
      const Scene& scene = kind == 2 ? two : one;
      const std::uint32_t allowance = kind == 1 ? 1000u : 5000u;
      CullerConfig cfg;
      cfg.stages = CullStage::frustum | CullStage::occlusion;
      cfg.occlusion.inner_boxes = false;     // its polytope would be drawn outside the rule
      cfg.occlusion.self_occlusion = false;  // no hidden credit from back faces
      cfg.occlusion.union_whole_only = whole_only;
      cfg.occlusion.occluder_free_triangles = allowance;
      const Culler c = Culler::build(scene, cfg);
      ASSERT_GT(c.cluster_count(), 100u);
      CullContext ctx = c.make_context();
      std::vector<CullReason> out(c.object_count());
      CullStats st;
      ASSERT_EQ(c.cull(view_at(glm::vec3(0, 0, 3), glm::vec3(0, 0, -1), 640, 360), ctx, {out, {}}, &st),
                CullStatus::ok);
      EXPECT_EQ(out[0], CullReason::visible);
      const std::string what =
          std::string(whole_only ? "whole only" : "parts allowed") + ", case " + std::to_string(kind);
      const auto drawn_whole = [&](std::uint32_t o) {
        const auto objects = ctx.occluder_objects();
        return std::find(objects.begin(), objects.end(), o) != objects.end();
      };
      if (kind == 0) {
        EXPECT_EQ(st.occluder_triangles, sphere_triangles) << what;
        EXPECT_TRUE(ctx.occluder_clusters().empty()) << what;
        for (std::size_t o = 1; o < out.size(); ++o) EXPECT_EQ(out[o], CullReason::occlusion) << what;
      } else if (kind == 1) {
        EXPECT_FALSE(drawn_whole(0)) << what;
        EXPECT_GT(st.occluder_triangles, 0u) << what;
        EXPECT_LE(st.occluder_triangles, allowance) << what;
        EXPECT_FALSE(ctx.occluder_clusters().empty()) << what;
      } else {
        const std::uint32_t second = static_cast<std::uint32_t>(out.size() - 1);
        EXPECT_EQ(out[second], CullReason::visible) << what;
        EXPECT_TRUE(drawn_whole(0)) << what;
        EXPECT_FALSE(drawn_whole(second)) << what;
        std::size_t second_clusters = 0;
        for (const std::uint32_t k : ctx.occluder_clusters()) {
          second_clusters += c.cluster(k).object == second ? 1u : 0u;
        }
        if (whole_only) {
          EXPECT_EQ(second_clusters, 0u) << what;
          EXPECT_EQ(st.occluder_triangles, sphere_triangles) << what;
        } else {
          EXPECT_GT(second_clusters, 0u) << what;
        }
      }
    }
  }
}

// Twelve tori of 1024 triangles side by side along x, their rings facing a camera on +z.
Scene torus_row() {
  Scene scene;
  Mesh torus;
  torus.primitives.push_back(make_torus(1.0f, 0.3f, 32, 16));
  const std::int32_t mi = scene.add_mesh(std::move(torus));
  for (int i = 0; i < 12; ++i) {
    LocalTransform t;
    t.translation = glm::vec3(3.0f * static_cast<float>(i) - 16.5f, 0.0f, 0.0f);
    t.rotation = glm::angleAxis(1.5707964f, glm::vec3(1, 0, 0));  // its ring facing the camera
    (void)scene.graph.add_node(invalid_node, "torus", t, mi);
  }
  scene.graph.update_all();
  return scene;
}

TEST(Culler, FutileFramesOfAStillViewShrinkTheFreeAllowance) {
  // A row of unclustered tori side by side, nothing behind them: drawing hides nothing. Frame 1
  // draws more than half the free allowance (and within it); each further frame of the same view
  // before the rest starts is futile and stays within the allowance halved futile_halvings times
  // per futile frame before it. After the rest, a probe of the same view, and then a view turned
  // by 20 degrees (past the doubled reprobe turn), get the whole allowance back. With
  // futile_halvings 0 every frame draws what frame 1 did.
  const Scene scene = torus_row();
  const View still = view_at(glm::vec3(0, 0, 20), glm::vec3(0, 0, -1), 640, 360);
  const View turned = view_at(glm::vec3(0, 0, 20), glm::vec3(std::sin(0.35f), 0, -std::cos(0.35f)), 640, 360);
  for (const std::uint32_t halvings : {2u, 0u}) {
    CullerConfig cfg;
    cfg.stages = CullStage::frustum | CullStage::occlusion;
    cfg.clusters.enabled = false;
    cfg.occlusion.futile_halvings = halvings;
    cfg.occlusion.occluder_free_triangles_per_unit = 0;  // twelve units: the allowance alone
    const std::uint64_t allowance = cfg.occlusion.occluder_free_triangles;
    const Culler c = Culler::build(scene, cfg);
    CullContext ctx = c.make_context();
    std::vector<CullReason> out(c.object_count());
    std::uint64_t first = 0;
    for (std::uint32_t frame = 0; frame < cfg.occlusion.futile_frames; ++frame) {
      CullStats st;
      ASSERT_EQ(c.cull(still, ctx, {out, {}}, &st), CullStatus::ok);
      ASSERT_FALSE(st.occlusion_rested) << "frame " << frame;
      EXPECT_EQ(st.occlusion.objects_culled, 0u) << "frame " << frame;
      if (frame == 0) {
        first = st.occluder_triangles;
        EXPECT_GT(first, allowance / 2);
        EXPECT_LE(first, allowance);
      } else if (halvings == 0) {
        EXPECT_EQ(st.occluder_triangles, first) << "frame " << frame;
      } else {
        EXPECT_LE(st.occluder_triangles, allowance >> (halvings * frame)) << "frame " << frame;
      }
    }
    for (std::uint32_t frame = 0; frame < cfg.occlusion.rest_frames; ++frame) {
      CullStats rested;
      ASSERT_EQ(c.cull(still, ctx, {out, {}}, &rested), CullStatus::ok);
      EXPECT_TRUE(rested.occlusion_rested) << "rest frame " << frame;
    }
    for (const View* v : {&still, &turned}) {
      CullStats probe;
      ASSERT_EQ(c.cull(*v, ctx, {out, {}}, &probe), CullStatus::ok);
      EXPECT_FALSE(probe.occlusion_rested);
      EXPECT_GT(probe.occluder_triangles, allowance / 2)
          << (v == &still ? "still" : "turned") << ", halvings " << halvings;
    }
  }
}

TEST(Culler, FewUnitsToTestCapTheFreeAllowance) {
  // A row of unclustered tori side by side, nothing behind them: drawing hides nothing, so a
  // frame draws at most its free allowance, which occluder_free_triangles_per_unit caps at that
  // many triangles per unit the stage tests (12 here).
  const Scene scene = torus_row();
  const std::uint64_t torus_triangles = scene.meshes[0].primitives[0].triangle_count();
  ASSERT_EQ(torus_triangles, 1024u);
  const View still = view_at(glm::vec3(0, 0, 20), glm::vec3(0, 0, -1), 640, 360);
  std::uint64_t uncapped = 0;
  for (const std::uint32_t per_unit : {0u, 64u, 128u}) {
    CullerConfig cfg;
    cfg.stages = CullStage::frustum | CullStage::occlusion;
    cfg.clusters.enabled = false;
    cfg.occlusion.occluder_free_triangles_per_unit = per_unit;
    const Culler c = Culler::build(scene, cfg);
    CullContext ctx = c.make_context();
    std::vector<CullReason> out(c.object_count());
    CullStats st;
    ASSERT_EQ(c.cull(still, ctx, {out, {}}, &st), CullStatus::ok);
    ASSERT_EQ(st.occlusion.objects_tested, 12u);
    EXPECT_EQ(st.occlusion.objects_culled, 0u);
    if (per_unit == 0) {
      uncapped = st.occluder_triangles;
      EXPECT_GT(uncapped, cfg.occlusion.occluder_free_triangles / 2);
    } else {
      // 12 x 64 = 768 admits no torus of 1024 triangles; 12 x 128 = 1536 admits one.
      EXPECT_LE(st.occluder_triangles, 12u * per_unit) << "per unit " << per_unit;
      EXPECT_EQ(st.occluder_triangles, per_unit == 64u ? 0u : torus_triangles) << "per unit " << per_unit;
    }
  }
}

TEST(Culler, ManyUnitsBehindAnOccluderStillPayForIt) {
  // A torus of 1024 triangles and 40 small boxes behind its tube: 41 units to test, so the
  // default cap of the free allowance (64 per unit) admits the torus and the boxes are culled.
  Scene scene;
  Mesh ring;
  ring.primitives.push_back(make_torus(1.0f, 0.6f, 32, 16));
  const std::uint32_t ring_triangles = ring.primitives[0].triangle_count();
  const std::int32_t ri = scene.add_mesh(std::move(ring));
  LocalTransform front;
  front.rotation = glm::angleAxis(1.5707964f, glm::vec3(1, 0, 0));  // its ring facing the camera
  (void)scene.graph.add_node(invalid_node, "torus", front, ri);
  Mesh box;
  box.primitives.push_back(make_box(glm::vec3(0.02f)));
  const std::int32_t bi = scene.add_mesh(std::move(box));
  for (int i = 0; i < 40; ++i) {
    LocalTransform t;
    const float a = 0.157f * static_cast<float>(i);
    t.translation = glm::vec3(std::cos(a), std::sin(a), -3.0f);  // behind the tube's centre line
    (void)scene.graph.add_node(invalid_node, "box", t, bi);
  }
  scene.graph.update_all();
  CullerConfig cfg;
  cfg.stages = CullStage::frustum | CullStage::occlusion;
  cfg.clusters.enabled = false;
  ASSERT_GT(std::uint64_t{cfg.occlusion.occluder_free_triangles_per_unit} * 41u, ring_triangles);
  const Culler c = Culler::build(scene, cfg);
  CullContext ctx = c.make_context();
  std::vector<CullReason> out(c.object_count());
  CullStats st;
  ASSERT_EQ(c.cull(view_at(glm::vec3(0, 0, 6), glm::vec3(0, 0, -1), 640, 360), ctx, {out, {}}, &st),
            CullStatus::ok);
  EXPECT_EQ(out[0], CullReason::visible);
  std::size_t culled = 0;
  for (std::size_t o = 1; o < out.size(); ++o) culled += out[o] == CullReason::occlusion ? 1u : 0u;
  EXPECT_GT(culled, 30u) << st.occluder_triangles << " occluder triangles";
}

TEST(Culler, SecondLookCullsWhatLaterOccludersHide) {
  // A clustered floor reaching from under the eye far down the view, and a wall across it 12
  // units ahead. The walk meets the floor first (its box is nearer) and tests its clusters before
  // the wall is drawn: the clusters behind the wall are kept by that test, and culled by the
  // second look at the finished buffer. None in front of the wall is ever culled.
  Scene scene;
  Mesh floor;
  floor.primitives.push_back(make_grid(64, 64, 40.0f, 80.0f));
  const std::int32_t fi = scene.add_mesh(std::move(floor));
  LocalTransform below;
  below.translation = glm::vec3(0.0f, -1.0f, -35.0f);  // z from +5 to -75
  (void)scene.graph.add_node(invalid_node, "floor", below, fi);
  Mesh wall;
  wall.primitives.push_back(make_box(glm::vec3(30.0f, 4.0f, 0.25f)));
  const std::int32_t wi = scene.add_mesh(std::move(wall));
  LocalTransform ahead;
  ahead.translation = glm::vec3(0.0f, 1.0f, -12.0f);
  (void)scene.graph.add_node(invalid_node, "wall", ahead, wi);
  scene.graph.update_all();
  std::size_t culled_behind[2] = {0, 0};
  for (const bool second_look : {false, true}) {
    CullerConfig cfg;
    cfg.stages = CullStage::frustum | CullStage::occlusion;
    cfg.occlusion.retest_kept_clusters = second_look;
    const Culler c = Culler::build(scene, cfg);
    ASSERT_GT(c.cluster_count(), 20u);
    CullContext ctx = c.make_context();
    std::vector<CullReason> objects(c.object_count()), clusters(c.cluster_count());
    ASSERT_EQ(c.cull(view_at(glm::vec3(0, 0, 0), glm::vec3(0, 0, -1), 640, 360), ctx, {objects, clusters}),
              CullStatus::ok);
    std::size_t behind = 0;
    for (std::uint32_t k = 0; k < c.cluster_count(); ++k) {
      const Aabb& b = c.cluster(k).aabb;
      if (clusters[k] == CullReason::frustum) continue;
      if (b.min.z > -11.75f) {
        EXPECT_NE(clusters[k], CullReason::occlusion) << "cluster " << k << " lies in front of the wall";
      } else if (b.max.z < -12.25f) {
        ++behind;
        culled_behind[second_look] += clusters[k] == CullReason::occlusion ? 1u : 0u;
      }
    }
    ASSERT_GT(behind, 10u);
    if (second_look) {
      EXPECT_EQ(culled_behind[1], behind) << "every cluster behind the wall";
    }
  }
  EXPECT_LT(culled_behind[0], culled_behind[1]) << "without the second look some were kept";
}

}  // namespace
}  // namespace cullkit
