// Moving, added and removed objects through the engine object API (Culler::set_world,
// add_object, remove_object, update): over many frames of seeded motion (gen:...,moving=F),
// random adds and removes, every structure reports exactly the world boxes a fresh computation
// gives (no stale box), never culls an object that a freshly built flat Culler over the same
// objects keeps or that has a point inside the view volume (brute force), keeps no removed id,
// and matches the fresh culler to a rounding sliver. Also: clusters of moved objects (boxes
// contain their world triangles in double under mirroring and shear; cones never cull a
// triangle that faces the eye), statuses (update_pending, bad ids, NaN), the BVH's SAH bound and
// the generated motion's determinism.
#include <cullkit/culling/culler.hpp>
#include <cullkit/raster/camera.hpp>
#include <cullkit/scene/open_scene.hpp>
#include <cullkit/scene/scene_motion.hpp>
#include <cullkit/spatial/bvh.hpp>

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>
#include <test_data.hpp>
#include "box_in_view.hpp"
#include "look_view.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace cullkit {
namespace {

constexpr CullStructure all_structures[] = {
    CullStructure::flat,   CullStructure::graph, CullStructure::octree, CullStructure::quadtree,
    CullStructure::kdtree, CullStructure::bsp,   CullStructure::bvh};

// A small view with a random field of view and far plane (the far distance drawn first).
View random_view(std::mt19937& rng, const Aabb& bounds) {
  const RandomLook l = random_look(rng, bounds);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  const float far = l.diag * (0.1f + 0.5f * u01(rng));
  const float fovy = 0.5f + u01(rng);
  View v = random_look_view(l, fovy, 0.1f, far, 64, 48);
  v.eye = l.eye;
  return v;
}

bool same_box(const Aabb& a, const Aabb& b) {
  if (a.empty() || b.empty()) return a.empty() && b.empty();
  return a.min == b.min && a.max == b.max;
}

// What the test knows about every live object, independently of the culler.
struct Truth {
  std::vector<char> live;
  std::vector<Aabb> local;
  std::vector<glm::mat4> world;
};

// One engine-style run: the scene's motion pushed through set_world, plus adds and removes.
void run_motion(CullStructure structure, const char* spec, int frames, int views_per_frame) {
  SCOPED_TRACE(std::string(to_string(structure)) + " " + spec);
  Scene scene = open_scene(spec);
  const SceneMotion motion = generate_motion(scene, motion_params(spec));
  ASSERT_FALSE(motion.nodes.empty());
  CullerConfig cfg;
  cfg.structure = structure;
  cfg.clusters.enabled = false;
  Culler culler = Culler::build(scene, cfg);
  CullContext ctx = culler.make_context();
  Truth truth;
  for (std::uint32_t o = 0; o < culler.object_count(); ++o) {
    const NodeId n = culler.object_node(o);
    truth.live.push_back(1);
    truth.local.push_back(scene.graph.mesh_bounds(scene.graph.mesh(n)).aabb);
    truth.world.push_back(scene.graph.world(n));
  }
  const Aabb bounds = compute_stats(scene).bounds;
  std::mt19937 rng(77);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  std::vector<CullReason> got, ref;
  std::size_t visible_total = 0, extra = 0, removed_total = 0, added_total = 0;
  for (int frame = 1; frame <= frames; ++frame) {
    // Motion: 0.5 s per frame so that objects travel far between checks.
    motion.apply(scene.graph, 0.5 * frame);
    scene.graph.update();
    for (const NodeId n : motion.nodes) {
      const std::uint32_t o = culler.object_of_node(n);
      if (o == 0xffffffffu) continue;  // removed below in an earlier frame
      ASSERT_EQ(culler.set_world(o, scene.graph.world(n)), ObjectStatus::ok);
      truth.world[o] = scene.graph.world(n);
    }
    // A few removes (scene objects or added ones) and adds (engine objects) each frame.
    for (int r = 0; r < 3; ++r) {
      const auto o = static_cast<std::uint32_t>(u01(rng) * static_cast<float>(truth.live.size() - 1));
      if (!truth.live[o]) {
        EXPECT_EQ(culler.remove_object(o), ObjectStatus::invalid_id);
        continue;
      }
      ASSERT_EQ(culler.remove_object(o), ObjectStatus::ok);
      truth.live[o] = 0;
      ++removed_total;
    }
    for (int a = 0; a < 4; ++a) {
      ObjectDesc d;
      const glm::vec3 half(1.0f + 10.0f * u01(rng), 1.0f + 20.0f * u01(rng), 1.0f + 10.0f * u01(rng));
      d.local_bounds = Aabb{-half, half};
      const glm::vec3 at = bounds.min + glm::vec3(u01(rng), u01(rng), u01(rng)) * (bounds.max - bounds.min);
      d.world =
          glm::translate(glm::mat4(1.0f), at) *
          glm::rotate(glm::mat4(1.0f), 6.28f * u01(rng), glm::normalize(glm::vec3(u01(rng), 1.0f, 0.2f)));
      d.triangles = 12;
      ObjectId id = no_object;
      ASSERT_EQ(culler.add_object(d, id), ObjectStatus::ok);
      if (id >= truth.live.size()) {
        truth.live.resize(id + 1, 0);
        truth.local.resize(id + 1);
        truth.world.resize(id + 1);
      }
      ASSERT_FALSE(truth.live[id]) << "a live id was handed out again";
      truth.live[id] = 1;
      truth.local[id] = d.local_bounds;
      truth.world[id] = d.world;
      ++added_total;
    }
    // Nothing is answered from a half-applied state.
    got.assign(culler.object_count(), CullReason::visible);
    ASSERT_EQ(culler.cull(random_view(rng, bounds), ctx, {got, {}}), CullStatus::update_pending);
    (void)culler.update();
    ASSERT_EQ(culler.object_count(), truth.live.size());

    // Every box is the fresh one; the reference is a flat Culler built from scratch over the
    // same objects through the engine API.
    Culler fresh = Culler::create([] {
      CullerConfig f;
      f.structure = CullStructure::flat;
      f.simd = SimdLevel::scalar;
      return f;
    }());
    std::vector<std::uint32_t> fresh_of(truth.live.size(), no_object);
    for (std::uint32_t o = 0; o < truth.live.size(); ++o) {
      ASSERT_EQ(culler.is_live(o), truth.live[o] != 0) << "object " << o;
      if (!truth.live[o]) {
        EXPECT_TRUE(culler.object_bounds(o).empty()) << "removed object " << o << " keeps a box";
        continue;
      }
      const Aabb expect = transform(truth.local[o], truth.world[o]);
      ASSERT_TRUE(same_box(culler.object_bounds(o), expect))
          << "stale box of object " << o << " frame " << frame;
      ObjectDesc d;
      d.local_bounds = truth.local[o];
      d.world = truth.world[o];
      ASSERT_EQ(fresh.add_object(d, fresh_of[o]), ObjectStatus::ok);
    }
    (void)fresh.update();
    CullContext fresh_ctx = fresh.make_context();
    for (int v = 0; v < views_per_frame; ++v) {
      const View view = random_view(rng, bounds);
      got.assign(culler.object_count(), CullReason::visible);
      ref.assign(fresh.object_count(), CullReason::visible);
      CullStats stats;
      ASSERT_EQ(culler.cull(view, ctx, {got, {}}, &stats), CullStatus::ok);
      ASSERT_EQ(fresh.cull(view, fresh_ctx, {ref, {}}), CullStatus::ok);
      std::size_t visible = 0;
      for (std::uint32_t o = 0; o < truth.live.size(); ++o) {
        const bool kept = got[o] == CullReason::visible;
        visible += kept;
        if (!truth.live[o]) {
          ASSERT_FALSE(kept) << "removed object " << o << " reported visible";
          continue;
        }
        const bool fresh_kept = ref[fresh_of[o]] == CullReason::visible;
        visible_total += fresh_kept;
        if (!kept) {
          ASSERT_FALSE(fresh_kept) << "culls object " << o << " that a fresh build keeps, frame " << frame;
          ASSERT_FALSE(test::box_definitely_visible(view, transform(truth.local[o], truth.world[o])))
              << "culls object " << o << " with a point in the view volume, frame " << frame;
        } else if (!fresh_kept) {
          ++extra;
        }
      }
      EXPECT_EQ(stats.objects_visible, visible) << "each survivor once";
    }
  }
  EXPECT_GT(visible_total, 0u) << "vacuous: the views saw nothing";
  EXPECT_GT(removed_total, 0u);
  EXPECT_GT(added_total, 0u);
  // Same box test over the same boxes: equal but for rounding in masked plane tests of nodes.
  EXPECT_LE(extra, visible_total / 100 + 5);
}

TEST(CullerMotion, EveryStructureFollowsMotionAddsAndRemoves) {
  const int d = test::sanitizer_divisor();
  for (const CullStructure s : all_structures) {
    run_motion(s, "gen:city:n=3000,seed=3,moving=0.2", 40 / d, 4);
    run_motion(s, "gen:scatter:n=2000,seed=4,moving=0.5", 20 / d, 4);
  }
}

TEST(CullerMotion, MultiViewFollowsMotion) {
  Scene scene = open_scene("gen:city:n=2000,seed=5,moving=0.3");
  const SceneMotion motion = generate_motion(scene, motion_params("gen:city:n=2000,seed=5,moving=0.3"));
  for (const CullStructure s : {CullStructure::bvh, CullStructure::octree, CullStructure::kdtree}) {
    CullerConfig cfg;
    cfg.structure = s;
    cfg.clusters.enabled = false;
    Culler culler = Culler::build(scene, cfg);
    CullContext ctx = culler.make_context(), single = culler.make_context();
    std::mt19937 rng(3);
    const Aabb bounds = compute_stats(scene).bounds;
    for (int frame = 1; frame <= 10; ++frame) {
      motion.apply(scene.graph, 0.7 * frame);
      scene.graph.update();
      for (const NodeId n : motion.nodes)
        ASSERT_EQ(culler.set_world(culler.object_of_node(n), scene.graph.world(n)), ObjectStatus::ok);
      ObjectDesc d;
      d.local_bounds = Aabb{glm::vec3(-3.0f), glm::vec3(3.0f)};
      d.world = glm::translate(glm::mat4(1.0f), bounds.center());
      ObjectId id;
      ASSERT_EQ(culler.add_object(d, id), ObjectStatus::ok);
      (void)culler.update();
      const View views[2] = {random_view(rng, bounds), random_view(rng, bounds)};
      std::vector<CullReason> a(culler.object_count()), b(culler.object_count()), one(culler.object_count());
      const CullOutputs outs[2] = {{a, {}}, {b, {}}};
      ASSERT_EQ(culler.cull_views(views, ctx, outs), CullStatus::ok);
      for (int v = 0; v < 2; ++v) {
        ASSERT_EQ(culler.cull(views[v], single, {one, {}}), CullStatus::ok);
        EXPECT_EQ(v == 0 ? a : b, one) << to_string(s) << " frame " << frame << " view " << v;
      }
    }
  }
}

// Clusters of a moved object: boxes from the mesh's local ones, so they contain the object's
// world triangles (computed in double) under any affine matrix; a cone that says "back-facing"
// must be right for every triangle of the cluster.
TEST(CullerMotion, ClustersOfMovedObjectsStayConservative) {
  Scene scene = open_scene("gen:scatter:n=40,seed=8");
  CullerConfig cfg;
  cfg.structure = CullStructure::bvh;
  cfg.stages = CullStage::frustum | CullStage::backface;
  cfg.clusters.per_mesh.assign(scene.meshes.size(), MeshClustering::always);
  Culler culler = Culler::build(scene, cfg);
  ASSERT_GT(culler.cluster_count(), 0u);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::size_t cone_checks = 0;
  for (int frame = 0; frame < 12; ++frame) {
    // Similarity (rotation + uniform scale), then mirrored, then sheared matrices.
    for (std::uint32_t o = 0; o < culler.object_count(); ++o) {
      glm::mat4 m =
          glm::translate(glm::mat4(1.0f), glm::vec3(u(rng), u(rng), u(rng)) * 50.0f) *
          glm::rotate(glm::mat4(1.0f), 3.0f * u(rng), glm::normalize(glm::vec3(u(rng), u(rng), 1.0f)));
      if (frame % 3 >= 1) m = m * glm::scale(glm::mat4(1.0f), glm::vec3(-1.5f, 1.5f, 1.5f));
      if (frame % 3 == 2) m[1][0] = 0.7f;  // shear x by y
      ASSERT_EQ(culler.set_world(o, m), ObjectStatus::ok);
    }
    (void)culler.update();
    for (std::uint32_t o = 0; o < culler.object_count(); ++o) {
      const glm::dmat4 w(culler.object_world(o));
      const double det = glm::determinant(glm::dmat3(w));
      const Mesh& mesh = scene.meshes[static_cast<std::size_t>(scene.graph.mesh(culler.object_node(o)))];
      const auto [k0, kn] = culler.object_clusters(o);
      for (std::uint32_t pi = 0; pi < mesh.primitives.size(); ++pi) {
        const Primitive& p = mesh.primitives[pi];
        for (std::uint32_t t = 0; t < p.triangle_count(); ++t) {
          const std::uint32_t k = culler.cluster_of_triangle(o, pi, t);
          ASSERT_NE(k, 0xffffffffu);
          ASSERT_GE(k, k0);
          ASSERT_LT(k, k0 + kn);
          const ClusterInfo& ci = culler.cluster(k);
          glm::dvec3 q[3];
          for (int j = 0; j < 3; ++j)
            q[j] = glm::dvec3(w * glm::dvec4(glm::dvec3(p.positions[p.indices[3 * t + j]]), 1.0));
          for (const glm::dvec3& x : q) {
            for (int a = 0; a < 3; ++a) {
              ASSERT_LE(double(ci.aabb.min[a]), x[a] + 1e-9 * (1.0 + std::fabs(x[a]))) << "frame " << frame;
              ASSERT_GE(double(ci.aabb.max[a]), x[a] - 1e-9 * (1.0 + std::fabs(x[a]))) << "frame " << frame;
            }
          }
          if (!(ci.cone_cutoff < 1.0f) || !ci.backface_safe) continue;
          // Front normal as the renderer sees it (mirroring flips the winding).
          glm::dvec3 n = glm::cross(q[1] - q[0], q[2] - q[0]);
          if (det < 0.0) n = -n;
          if (glm::length(n) < 1e-12) continue;
          for (int e = 0; e < 8; ++e) {
            const glm::dvec3 eye = glm::dvec3(ci.sphere.center) +
                                   glm::dvec3(u(rng), u(rng), u(rng)) * (4.0 * ci.sphere.radius + 1.0);
            const glm::dvec3 d = glm::normalize(glm::dvec3(ci.cone_apex) - eye);
            if (glm::dot(d, glm::dvec3(ci.cone_axis)) < double(ci.cone_cutoff) + 1e-4) continue;
            ++cone_checks;
            EXPECT_LE(glm::dot(n, eye - q[0]), 1e-6 * glm::length(n) * (1.0 + glm::length(eye)))
                << "cone culls a triangle facing the eye, frame " << frame;
          }
        }
      }
    }
  }
  EXPECT_GT(cone_checks, 0u) << "vacuous: no cone ever culled";
}

TEST(CullerMotion, StatusesAndBadInput) {
  Culler c = Culler::create(CullerConfig{});
  EXPECT_EQ(c.object_count(), 0u);
  CullContext ctx = c.make_context();
  std::vector<CullReason> out;
  const View view = make_view(look_at_matrix(glm::vec3(0, 0, 10), glm::vec3(0), glm::vec3(0, 1, 0)),
                              perspective_matrix(1.0f, 1.0f, 0.1f, 100.0f), 64, 64);
  EXPECT_EQ(c.cull(view, ctx, {out, {}}), CullStatus::ok);
  ObjectDesc d;
  d.local_bounds = Aabb{glm::vec3(-1.0f), glm::vec3(1.0f)};
  ObjectId id = no_object;
  ASSERT_EQ(c.add_object(d, id), ObjectStatus::ok);
  out.assign(1, CullReason::visible);
  EXPECT_EQ(c.cull(view, ctx, {out, {}}), CullStatus::update_pending);
  EXPECT_EQ(c.update().added, 1u);
  ASSERT_EQ(c.cull(view, ctx, {out, {}}), CullStatus::ok);
  EXPECT_EQ(out[0], CullReason::visible);
  glm::mat4 bad(1.0f);
  bad[3][0] = std::nanf("");
  EXPECT_EQ(c.set_world(id, bad), ObjectStatus::non_finite);
  bad[3][0] = 3e38f;
  bad[0][0] = 3e38f;
  EXPECT_EQ(c.set_world(id, bad), ObjectStatus::non_finite) << "a box overflowing float";
  EXPECT_EQ(c.set_world(id + 1, glm::mat4(1.0f)), ObjectStatus::invalid_id);
  const std::vector<glm::vec3> pos = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const std::vector<std::uint32_t> idx = {0, 1, 3};
  ObjectDesc m;
  m.occluder = {pos, idx};
  ObjectId other;
  EXPECT_EQ(c.add_object(m, other), ObjectStatus::invalid_mesh);
  m.occluder.indices = std::span<const std::uint32_t>(idx.data(), 2);
  EXPECT_EQ(c.add_object(m, other), ObjectStatus::invalid_mesh);
  EXPECT_EQ(c.add_object(ObjectDesc{}, other), ObjectStatus::invalid_mesh) << "no bounds at all";
  // Moving it behind the camera culls it; removing it keeps it culled and frees the id.
  ASSERT_EQ(c.set_world(id, glm::translate(glm::mat4(1.0f), glm::vec3(0, 0, 50))), ObjectStatus::ok);
  (void)c.update();
  ASSERT_EQ(c.cull(view, ctx, {out, {}}), CullStatus::ok);
  EXPECT_EQ(out[0], CullReason::frustum);
  ASSERT_EQ(c.remove_object(id), ObjectStatus::ok);
  EXPECT_EQ(c.remove_object(id), ObjectStatus::invalid_id);
  EXPECT_EQ(c.update().removed, 1u);
  EXPECT_FALSE(c.is_live(id));
  ASSERT_EQ(c.add_object(d, other), ObjectStatus::ok);
  EXPECT_EQ(other, id) << "flat: a removed id is reused at once";
  (void)c.update();
  ASSERT_EQ(c.cull(view, ctx, {out, {}}), CullStatus::ok);
  EXPECT_EQ(out[0], CullReason::visible);
  EXPECT_STREQ(to_string(CullStatus::update_pending),
               "objects were moved, added or removed since the last Culler::update()");
  EXPECT_STREQ(to_string(ObjectStatus::invalid_id), "no live object has this id");
}

// set_worlds() is set_world() per pair: the same boxes and results; a refused pair (a bad id, a
// NaN matrix) is reported while the others apply; spans of different sizes apply nothing.
TEST(CullerMotion, SetWorldsMatchesSetWorldPerId) {
  const char* spec = "gen:city:n=2000,seed=2,moving=0.1";
  Scene scene = open_scene(spec);
  const SceneMotion motion = generate_motion(scene, motion_params(spec));
  CullerConfig cfg;
  cfg.clusters.enabled = false;
  Culler a = Culler::build(scene, cfg), b = Culler::build(scene, cfg);
  motion.apply(scene.graph, 1.5);
  scene.graph.update();
  std::vector<ObjectId> ids;
  std::vector<glm::mat4> worlds;
  for (const NodeId n : motion.nodes) {
    ids.push_back(a.object_of_node(n));
    worlds.push_back(scene.graph.world(n));
  }
  ASSERT_GT(ids.size(), 20u);
  const glm::mat4 before = b.object_world(ids[0]);
  EXPECT_EQ(b.set_worlds(ids, std::span<const glm::mat4>(worlds).first(worlds.size() - 1)),
            ObjectStatus::invalid_id);
  EXPECT_EQ(b.object_world(ids[0]), before) << "a size mismatch applies nothing";
  for (std::size_t k = 0; k < ids.size(); ++k) ASSERT_EQ(a.set_world(ids[k], worlds[k]), ObjectStatus::ok);
  ASSERT_EQ(b.set_worlds(ids, worlds), ObjectStatus::ok);
  (void)a.update();
  (void)b.update();
  for (std::uint32_t o = 0; o < a.object_count(); ++o) {
    ASSERT_TRUE(same_box(a.object_bounds(o), b.object_bounds(o))) << "object " << o;
  }
  // A bad id and a NaN matrix among good pairs.
  std::vector<ObjectId> mixed = {ids[1], 0xfffffff0u, ids[2], ids[3]};
  std::vector<glm::mat4> mw = {worlds[1], worlds[1], glm::mat4(std::nanf("")), worlds[3]};
  mw[0][3].x += 5.0f;
  mw[3][3].z += 5.0f;
  EXPECT_EQ(b.set_worlds(mixed, mw), ObjectStatus::invalid_id);
  (void)b.update();
  EXPECT_EQ(b.object_world(ids[1]), mw[0]);
  EXPECT_EQ(b.object_world(ids[2]), worlds[2]) << "the NaN matrix was refused";
  EXPECT_EQ(b.object_world(ids[3]), mw[3]);
}

// The BVH is refit every frame and rebuilt past the stated factor: after many frames of 10%
// motion its SAH cost stays within that factor of its cost right after its last build.
TEST(CullerMotion, BvhSahStaysBounded) {
  const char* spec = "gen:city:n=5000,seed=9,moving=0.1";
  Scene scene = open_scene(spec);
  const SceneMotion motion = generate_motion(scene, motion_params(spec));
  CullerConfig cfg;
  cfg.clusters.enabled = false;
  Culler culler = Culler::build(scene, cfg);
  bool rebuilt = false;
  for (int frame = 1; frame <= 200 / test::sanitizer_divisor(); ++frame) {
    motion.apply(scene.graph, frame / 6.0);
    scene.graph.update();
    for (const NodeId n : motion.nodes)
      ASSERT_EQ(culler.set_world(culler.object_of_node(n), scene.graph.world(n)), ObjectStatus::ok);
    const UpdateStats st = culler.update();
    EXPECT_EQ(st.moved, motion.nodes.size());
    if (st.rebuilt) {
      rebuilt = true;
    } else {
      EXPECT_LE(st.sah_ratio, Culler::bvh_rebuild_factor) << "frame " << frame;
    }
  }
  (void)rebuilt;  // whether a rebuild was needed depends on the paths; both are valid
}

// The BVH refit over moved slots: the static root is exactly the union of every object's world
// box after each frame of motion (min/max unions are exact, so no tolerance), and with the
// objects back at their built places the refit SAH cost is a fresh binned-SAH build's, as
// Bvh::sah_cost() computes it in double (the refit keeps each leaf's share between refits).
TEST(CullerMotion, BvhRefitIsExactAndItsSahMatchesAFreshBuild) {
  const char* spec = "gen:city:n=3000,seed=4,moving=0.1";
  Scene scene = open_scene(spec);
  const SceneMotion motion = generate_motion(scene, motion_params(spec));
  CullerConfig cfg;
  cfg.clusters.enabled = false;
  Culler culler = Culler::build(scene, cfg);
  std::vector<ObjectId> ids;
  for (const NodeId n : motion.nodes) ids.push_back(culler.object_of_node(n));
  ASSERT_GT(ids.size(), 100u);
  std::vector<glm::mat4> worlds(ids.size());
  const auto root_matches_union = [&](int frame) {
    Aabb all;
    for (std::uint32_t o = 0; o < culler.object_count(); ++o) all.expand(culler.object_bounds(o));
    std::vector<StructureNode> nodes;
    culler.structure_nodes(0, nodes);
    ASSERT_FALSE(nodes.empty());
    EXPECT_TRUE(same_box(nodes[0].box, all)) << "frame " << frame;
  };
  for (int frame = 1; frame <= 30; ++frame) {
    motion.apply(scene.graph, frame / 10.0);
    scene.graph.update();
    for (std::size_t k = 0; k < ids.size(); ++k) worlds[k] = scene.graph.world(motion.nodes[k]);
    ASSERT_EQ(culler.set_worlds(ids, worlds), ObjectStatus::ok);
    const UpdateStats us = culler.update();
    ASSERT_FALSE(us.rebuilt) << "the test wants a refit tree";
    root_matches_union(frame);
  }
  motion.apply(scene.graph, 0.0);
  scene.graph.update();
  for (std::size_t k = 0; k < ids.size(); ++k) worlds[k] = scene.graph.world(motion.nodes[k]);
  ASSERT_EQ(culler.set_worlds(ids, worlds), ObjectStatus::ok);
  const UpdateStats us = culler.update();
  ASSERT_FALSE(us.rebuilt);
  root_matches_union(0);
  std::vector<BoxPrimitive> prims;
  for (std::uint32_t o = 0; o < culler.object_count(); ++o) prims.push_back({o, culler.object_bounds(o)});
  BvhConfig bc;
  bc.max_leaf_size = cfg.leaf_size;
  bc.intersection_cost = 0.125f;  // the culler's leaf-box cost
  const double fresh = Bvh::build(prims, bc).sah_cost();
  EXPECT_NEAR(us.sah_cost, fresh, 1e-5 * fresh);
}

// The BVH's two trees: objects that move stay in the static tree and are refit there, objects
// added after the build wait in the side list and the moving tree, and a full rebuild puts them
// into the static tree; through all of it the BVH keeps every object a flat Culler given the
// same matrices keeps.
TEST(CullerMotion, BvhRefitsMoversAndTakesAddedObjectsIntoTheStaticTree) {
  const char* spec = "gen:city:n=3000,seed=5,moving=0.1";
  Scene scene = open_scene(spec);
  const SceneMotion motion = generate_motion(scene, motion_params(spec));
  ASSERT_GT(motion.nodes.size(), 250u);
  CullerConfig cfg;
  cfg.clusters.enabled = false;
  Culler bvh = Culler::build(scene, cfg);
  cfg.structure = CullStructure::flat;
  Culler flat = Culler::build(scene, cfg);
  CullContext bctx = bvh.make_context(), fctx = flat.make_context();
  const Aabb bounds = compute_stats(scene).bounds;
  std::mt19937 rng(5);
  std::vector<CullReason> got, ref;
  std::size_t kept_total = 0;
  const auto move = [&](std::uint32_t o, const glm::mat4& w) {
    ASSERT_EQ(bvh.set_world(o, w), ObjectStatus::ok);
    ASSERT_EQ(flat.set_world(o, w), ObjectStatus::ok);
  };
  const auto step = [&] {
    const UpdateStats us = bvh.update();
    (void)flat.update();
    got.assign(bvh.object_count(), CullReason::visible);
    ref.assign(flat.object_count(), CullReason::visible);
    for (int v = 0; v < 3; ++v) {
      const View view = random_view(rng, bounds);
      EXPECT_EQ(bvh.cull(view, bctx, {got, {}}), CullStatus::ok);
      EXPECT_EQ(flat.cull(view, fctx, {ref, {}}), CullStatus::ok);
      for (std::uint32_t o = 0; o < got.size(); ++o) {
        if (ref[o] != CullReason::visible) continue;
        ++kept_total;
        EXPECT_EQ(got[o], CullReason::visible) << "the BVH culls object " << o << " that flat keeps";
      }
    }
    return us;
  };
  // Phase A: the generated movers move; they stay in the static tree (nothing waits or is rebuilt
  // while the refit tree stays within the factor).
  UpdateStats us;
  for (int f = 1; f <= 5; ++f) {
    motion.apply(scene.graph, 0.3 * f);
    scene.graph.update();
    for (const NodeId n : motion.nodes) move(bvh.object_of_node(n), scene.graph.world(n));
    us = step();
    EXPECT_EQ(us.moving, 0u) << "frame " << f;
    EXPECT_LE(us.sah_ratio, Culler::bvh_rebuild_factor) << "frame " << f;
  }
  // Phase B: 40 objects added (the same to both cullers), then moved: they wait in the side list
  // (too few for a rebuild of the moving tree).
  std::vector<std::uint32_t> added;
  for (int a = 0; a < 40; ++a) {
    ObjectDesc d;
    d.local_bounds = Aabb{glm::vec3(-2.0f), glm::vec3(2.0f)};
    const glm::vec3 at =
        bounds.min + glm::vec3(0.02f * a, 0.5f, 1.0f - 0.02f * a) * (bounds.max - bounds.min);
    d.world = glm::translate(glm::mat4(1.0f), at);
    ObjectId ib = no_object, iff = no_object;
    ASSERT_EQ(bvh.add_object(d, ib), ObjectStatus::ok);
    ASSERT_EQ(flat.add_object(d, iff), ObjectStatus::ok);
    ASSERT_EQ(ib, iff);
    added.push_back(ib);
  }
  us = step();
  EXPECT_EQ(us.added, 40u);
  EXPECT_EQ(us.moving, 40u);
  for (int f = 0; f < 5; ++f) {
    for (const std::uint32_t o : added)
      move(o, glm::translate(glm::mat4(1.0f), glm::vec3(0.0f, 0.0f, 3.0f)) * bvh.object_world(o));
    us = step();
    EXPECT_EQ(us.moving, 40u) << "update " << f;
  }
  // Phase C: more than 1/16 of the static tree removed: a full rebuild puts the added objects
  // into the static tree.
  const std::size_t n = bvh.object_count() - added.size();
  std::size_t removed = 0;
  for (std::uint32_t o = 0; o < n && removed < n / 8; o += 3) {
    if (std::find(added.begin(), added.end(), o) != added.end()) continue;
    ASSERT_EQ(bvh.remove_object(o), ObjectStatus::ok);
    ASSERT_EQ(flat.remove_object(o), ObjectStatus::ok);
    ++removed;
  }
  us = step();
  EXPECT_TRUE(us.rebuilt);
  EXPECT_EQ(us.moving, 0u) << "the added objects joined the static tree";
  EXPECT_GT(us.sah_cost, 0.0);
  EXPECT_GT(kept_total, 0u) << "vacuous: the views saw nothing";
}

TEST(CullerMotion, GeneratedMotionIsDeterministicAndChecked) {
  const char* spec = "gen:city:n=1000,seed=2,moving=0.1";
  const Scene a = open_scene(spec), b = open_scene(spec);
  const SceneMotion ma = generate_motion(a, motion_params(spec)),
                    mb = generate_motion(b, motion_params(spec));
  ASSERT_EQ(ma.nodes, mb.nodes);
  EXPECT_NEAR(static_cast<double>(ma.nodes.size()), 100.0, 2.0);
  for (std::size_t i = 0; i < ma.nodes.size(); ++i) {
    const LocalTransform l0 = ma.local_at(i, 0.0), l1 = ma.local_at(i, 1.0);
    EXPECT_LT(glm::length(l0.translation - ma.base[i].translation), 1e-3f) << "starts where generated";
    EXPECT_GT(glm::length(l1.translation - l0.translation), 1.0f) << "moves at 4-12 m/s";
    EXPECT_EQ(l1.translation, mb.local_at(i, 1.0).translation);
  }
  EXPECT_EQ(motion_params("gen:city:n=10").fraction, 0.0);
  EXPECT_THROW((void)open_scene("gen:city:n=10,moving=2"), std::exception);
  EXPECT_THROW((void)motion_params("gen:city:n=10,moving=x"), std::exception);
}

}  // namespace
}  // namespace cullkit
