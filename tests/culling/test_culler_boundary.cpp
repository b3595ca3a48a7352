// The Culler at the engine boundary: it owns what cull() reads (a scene moved, changed or
// destroyed after build changes nothing), contexts carry a build generation, bad input is refused
// with a message naming the node (never an abort inside meshoptimizer, never a silent empty box),
// a graph that gained nodes after build is reported, visible ids come out as a span, meshlets are
// shared by the instances of a mesh and their transformed cones stay conservative.
#include <cullkit/culling/culler.hpp>
#include <cullkit/raster/camera.hpp>
#include <cullkit/scene/mesh_generators.hpp>
#include <cullkit/scene/open_scene.hpp>

#include <gtest/gtest.h>

#include "look_view.hpp"
#include "test_scenes.hpp"

#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace cullkit {
namespace {

View view_at(const glm::vec3& eye, const glm::vec3& dir, int w = 160, int h = 90) {
  return look_view(eye, dir, w, h, 3000.0f);
}

// Street-level views over a city (occlusion hides a lot from there).
std::vector<View> street_views(const Scene& scene) {
  const glm::vec3 c = compute_stats(scene).bounds.center();
  std::vector<View> views;
  for (int i = 0; i < 6; ++i) {
    const float a = 1.1f * static_cast<float>(i);
    views.push_back(view_at(c + glm::vec3(30.0f * std::cos(a), 2.0f, 30.0f * std::sin(a)),
                            glm::vec3(std::sin(a), -0.02f, std::cos(a))));
  }
  return views;
}

// Per-view reasons of every object.
std::vector<std::vector<CullReason>> cull_all(const Culler& c, CullContext& ctx,
                                              const std::vector<View>& views) {
  std::vector<std::vector<CullReason>> out;
  for (const View& v : views) {
    std::vector<CullReason> r(c.object_count());
    EXPECT_EQ(c.cull(v, ctx, {r, {}}), CullStatus::ok);
    out.push_back(std::move(r));
  }
  return out;
}

using test::one_mesh_scene;

// The message of the std::invalid_argument Culler::build throws ("" when it does not throw).
std::string build_error(const Scene& scene, const CullerConfig& cfg = {}) {
  try {
    (void)Culler::build(scene, cfg);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(CullerBoundary, SceneMovedAndDestroyedAfterBuild) {
  auto original = std::make_unique<Scene>(open_scene("gen:city:n=1500,seed=2"));
  const std::vector<View> views = street_views(*original);
  CullerConfig cfg;
  cfg.stages = CullStage::frustum | CullStage::occlusion;
  const Culler c = Culler::build(*original, cfg);
  CullContext ctx = c.make_context();
  const auto before = cull_all(c, ctx, views);
  auto moved = std::make_unique<Scene>(std::move(*original));
  original.reset();  // the scene the culler was built from no longer exists
  EXPECT_EQ(cull_all(c, ctx, views), before);
  moved.reset();  // and neither does the variable it was moved into
  EXPECT_EQ(cull_all(c, ctx, views), before);
  EXPECT_EQ(c.cluster_of_triangle(0, 0, 0), 0xffffffffu);  // reads the snapshot, not the scene
}

TEST(CullerBoundary, ObjectsMovedAfterBuildDoNotLeakIntoTheAnswer) {
  // Occluders are drawn from the build's snapshot: moving every other building far away after
  // build must change nothing (before, occluders came from the live graph while the occludee
  // boxes were the build's: a mix).
  Scene scene = open_scene("gen:city:n=1500,seed=2");
  const std::vector<View> views = street_views(scene);
  CullerConfig cfg;
  cfg.stages = CullStage::frustum | CullStage::occlusion;
  const Culler c = Culler::build(scene, cfg);
  CullContext ctx = c.make_context();
  const auto before = cull_all(c, ctx, views);
  std::size_t occluded = 0;
  for (const auto& r : before)
    occluded += static_cast<std::size_t>(std::count(r.begin(), r.end(), CullReason::occlusion));
  ASSERT_GT(occluded, 0u);
  for (NodeId n = 0; n < scene.graph.size(); n += 2) {
    if (scene.graph.mesh(n) == no_mesh) continue;
    LocalTransform t = scene.graph.local(n);
    t.translation.y += 5000.0f;
    scene.graph.set_local(n, t);
  }
  scene.graph.update();
  EXPECT_EQ(cull_all(c, ctx, views), before);
  // A fresh build sees the moved scene and keeps more (the moved occluders are gone).
  const Culler fresh = Culler::build(scene, cfg);
  CullContext fctx = fresh.make_context();
  EXPECT_NE(cull_all(fresh, fctx, views), before);
}

TEST(CullerBoundary, GenerationRefusesEveryOlderContext) {
  const Scene scene = one_mesh_scene(make_box(glm::vec3(1.0f)));
  const View v = view_at(glm::vec3(0, 0, 5), glm::vec3(0, 0, -1));
  std::vector<CullReason> out(1);
  std::optional<Culler> culler;
  std::vector<CullContext> contexts;
  for (int i = 0; i < 40; ++i) {
    culler.reset();  // frees the old state first, so the new one may well reuse its address
    culler.emplace(Culler::build(scene, CullerConfig{}));
    contexts.push_back(culler->make_context());
    EXPECT_EQ(culler->cull(v, contexts.back(), {out, {}}), CullStatus::ok) << i;
    for (int old = 0; old < i; ++old) {
      EXPECT_EQ(culler->cull(v, contexts[static_cast<std::size_t>(old)], {out, {}}),
                CullStatus::context_mismatch)
          << "rebuild " << i << " accepted the context of build " << old;
    }
  }
  // Another live culler's context, and a context no culler made, are refused too.
  const Culler other = Culler::build(scene, CullerConfig{});
  CullContext other_ctx = other.make_context();
  EXPECT_EQ(culler->cull(v, other_ctx, {out, {}}), CullStatus::context_mismatch);
  CullContext blank;
  EXPECT_EQ(culler->cull(v, blank, {out, {}}), CullStatus::context_mismatch);
  // Moving a culler keeps its generation: its contexts stay valid.
  Culler moved = std::move(*culler);
  EXPECT_EQ(moved.cull(v, contexts.back(), {out, {}}), CullStatus::ok);
  EXPECT_EQ(moved.cull(v, other_ctx, {out, {}}), CullStatus::context_mismatch);
}

TEST(CullerBoundary, NonFiniteTranslationOnABoxIsRefused) {
  for (const float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    LocalTransform t;
    t.translation = glm::vec3(1.0f, bad, 0.0f);
    const std::string e = build_error(one_mesh_scene(make_box(glm::vec3(1.0f)), t));
    EXPECT_NE(e.find("node 0"), std::string::npos) << e;
    EXPECT_NE(e.find("not finite"), std::string::npos) << e;
  }
}

TEST(CullerBoundary, NonFiniteInputOnAClusteredMeshIsRefusedBeforeMeshoptimizer) {
  const Primitive sphere = make_uv_sphere(1.0f, 32, 16);  // 960 triangles: clustered by default
  ASSERT_GE(sphere.triangle_count(), 256u);
  LocalTransform t;
  t.translation = glm::vec3(std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f);
  std::string e = build_error(one_mesh_scene(sphere, t));
  EXPECT_NE(e.find("node 0"), std::string::npos) << e;
  EXPECT_NE(e.find("world matrix is not finite"), std::string::npos) << e;
  // A non-finite vertex (the node's bounds cannot be finite either).
  Primitive bad_vertex = sphere;
  bad_vertex.positions[7].z = std::numeric_limits<float>::infinity();
  e = build_error(one_mesh_scene(bad_vertex));
  EXPECT_NE(e.find("vertex 7"), std::string::npos) << e;
  EXPECT_NE(e.find("node 0"), std::string::npos) << e;
  // An index past the vertices, and a partial triangle.
  Primitive bad_index = sphere;
  bad_index.indices[5] = static_cast<std::uint32_t>(bad_index.positions.size());
  e = build_error(one_mesh_scene(bad_index));
  EXPECT_NE(e.find("index 5"), std::string::npos) << e;
  Primitive partial = sphere;
  partial.indices.pop_back();
  EXPECT_NE(build_error(one_mesh_scene(partial)).find("whole number of triangles"), std::string::npos);
  // A finite matrix whose scale overflows float in world space.
  LocalTransform huge;
  huge.scale = glm::vec3(3e38f);
  huge.translation = glm::vec3(3e38f);
  EXPECT_NE(build_error(one_mesh_scene(sphere, huge)), "");
}

TEST(CullerBoundary, GraphNeedingUpdateIsRefused) {
  Scene s;
  Mesh m;
  m.primitives.push_back(make_box(glm::vec3(1.0f)));
  const std::int32_t mi = s.add_mesh(std::move(m));
  (void)s.graph.add_node(invalid_node, "a", LocalTransform{}, mi);
  s.graph.update();
  (void)s.graph.add_node(invalid_node, "b", LocalTransform{}, mi);  // no update()
  std::string e = build_error(s);
  EXPECT_NE(e.find("update()"), std::string::npos) << e;
  EXPECT_NE(e.find("node 1"), std::string::npos) << e;
  s.graph.update();
  EXPECT_EQ(build_error(s), "");
  LocalTransform t;
  t.translation = glm::vec3(3, 0, 0);
  s.graph.set_local(0, t);  // moved, no update()
  e = build_error(s);
  EXPECT_NE(e.find("node 0"), std::string::npos) << e;
}

TEST(CullerBoundary, NodeWithoutASceneMeshIsRefused) {
  Scene s = one_mesh_scene(make_box(glm::vec3(1.0f)));
  const std::int32_t orphan = s.graph.add_mesh_bounds(s.graph.mesh_bounds(0));  // no Scene::meshes entry
  (void)s.graph.add_node(invalid_node, "orphan", LocalTransform{}, orphan);
  s.graph.update();
  const std::string e = build_error(s);
  EXPECT_NE(e.find("node 1 ('orphan') refers to mesh 1"), std::string::npos) << e;
}

TEST(CullerBoundary, NodesAddedAfterBuildAreReported) {
  Scene s = one_mesh_scene(make_box(glm::vec3(1.0f)));
  const View v = view_at(glm::vec3(0, 0, 5), glm::vec3(0, 0, -1));
  std::vector<CullReason> out(2);
  Culler c = Culler::build(s, CullerConfig{});
  CullContext ctx = c.make_context();
  ASSERT_EQ(c.cull(v, ctx, {out, {}}), CullStatus::ok);
  // Moving an object is not a structural change: the answer stays the build's.
  LocalTransform t;
  t.translation = glm::vec3(0, 100, 0);
  s.graph.set_local(0, t);
  s.graph.update();
  EXPECT_EQ(c.cull(v, ctx, {out, {}}), CullStatus::ok);
  EXPECT_EQ(out[0], CullReason::visible);
  // A node added after build: never silently left out.
  (void)s.graph.add_node(invalid_node, "late", LocalTransform{}, 0);
  s.graph.update();
  EXPECT_EQ(c.cull(v, ctx, {out, {}}), CullStatus::scene_changed);
  // Also after the scene moved elsewhere (the culler follows the graph's revision, not its address).
  Scene moved = std::move(s);
  EXPECT_EQ(c.cull(v, ctx, {out, {}}), CullStatus::scene_changed);
  c = Culler::build(moved, CullerConfig{});
  ctx = c.make_context();
  ASSERT_EQ(c.cull(v, ctx, {out, {}}), CullStatus::ok);
  EXPECT_EQ(c.object_count(), 2u);
  // Assigning another graph over the built one is a change; a copy of it is not.
  Scene copy = moved;
  (void)copy.graph.add_node(invalid_node, "in the copy only", LocalTransform{}, 0);
  EXPECT_EQ(c.cull(v, ctx, {out, {}}), CullStatus::ok);
  moved.graph = SceneGraph{};
  EXPECT_EQ(c.cull(v, ctx, {out, {}}), CullStatus::scene_changed);
}

TEST(CullerBoundary, VisibleIdsAreExactlyTheVisibleObjects) {
  const Scene scene = open_scene("gen:rooms:n=600,seed=5");
  const glm::vec3 c = compute_stats(scene).bounds.center();
  for (const CullStructure st : {CullStructure::flat, CullStructure::graph, CullStructure::octree,
                                 CullStructure::kdtree, CullStructure::bsp, CullStructure::bvh}) {
    CullerConfig cfg;
    cfg.structure = st;
    cfg.stages = CullStage::all;
    const Culler culler = Culler::build(scene, cfg);
    CullContext ctx = culler.make_context();
    std::vector<CullReason> out(culler.object_count());
    std::vector<std::uint32_t> ids(culler.object_count(), 0xdeadbeefu);
    std::size_t count = 12345;
    for (int i = 0; i < 5; ++i) {
      const float a = 1.3f * static_cast<float>(i);
      CullStats stats;
      ASSERT_EQ(culler.cull(view_at(c + glm::vec3(2.0f * std::cos(a), 0.2f, 2.0f * std::sin(a)),
                                    glm::vec3(std::sin(a), -0.1f, std::cos(a))),
                            ctx, {out, {}, ids, &count}, &stats),
                CullStatus::ok);
      std::vector<std::uint32_t> expected;
      for (std::uint32_t o = 0; o < out.size(); ++o) {
        if (out[o] == CullReason::visible) expected.push_back(o);
      }
      ASSERT_EQ(count, expected.size()) << to_string(st) << " view " << i;
      EXPECT_EQ(count, stats.objects_visible);
      std::vector<std::uint32_t> got(ids.begin(), ids.begin() + static_cast<std::ptrdiff_t>(count));
      std::sort(got.begin(), got.end());
      EXPECT_EQ(got, expected) << to_string(st) << " view " << i;
      EXPECT_LT(count, out.size()) << "the view should cull something";
    }
    // A span shorter than the object count is refused before anything is written.
    std::vector<std::uint32_t> short_ids(culler.object_count() - 1);
    EXPECT_EQ(culler.cull(view_at(c, glm::vec3(1, 0, 0)), ctx, {out, {}, short_ids, &count}),
              CullStatus::output_too_small);
  }
}

TEST(CullerBoundary, ClusteringChosenPerMesh) {
  Scene s;
  for (int i = 0; i < 2; ++i) {
    Mesh m;
    m.primitives.push_back(i == 0 ? make_uv_sphere(1.0f, 32, 16) : make_box(glm::vec3(1.0f)));
    const std::int32_t mi = s.add_mesh(std::move(m));
    LocalTransform t;
    t.translation = glm::vec3(4.0f * static_cast<float>(i), 0, 0);
    (void)s.graph.add_node(invalid_node, "", t, mi);
  }
  s.graph.update();
  CullerConfig cfg;
  const Culler automatic = Culler::build(s, cfg);
  EXPECT_GT(automatic.object_clusters(0).second, 1u);  // the sphere
  EXPECT_EQ(automatic.object_clusters(1).second, 0u);  // the box is one unit
  cfg.clusters.per_mesh = {MeshClustering::never, MeshClustering::always};
  const Culler swapped = Culler::build(s, cfg);
  EXPECT_EQ(swapped.object_clusters(0).second, 0u);
  EXPECT_EQ(swapped.object_clusters(1).second, 1u);  // 12 triangles fit one meshlet
  EXPECT_EQ(swapped.cluster(0).triangle_count, 12u);
  cfg.clusters.per_mesh = {MeshClustering::never};
  EXPECT_NE(build_error(s, cfg).find("per_mesh"), std::string::npos);
}

// World position of vertex i of object o's primitive under its node's world matrix.
glm::dvec3 world_vertex(const glm::mat4& w, const glm::vec3& p) {
  return glm::dvec3(glm::dmat4(w) * glm::dvec4(glm::dvec3(p), 1.0));
}

TEST(CullerBoundary, SharedMeshletsTransformConservatively) {
  // One closed mesh, instanced under rotations, uniform scales, a mirror, and a non-uniform scale
  // (the recomputed path): every instance has the same meshlets; every cluster's box and sphere
  // enclose its world triangles, and whenever its cone says "back-facing" from an eye, every one
  // of its triangles faces away from that eye (in double, with the renderer's winding).
  Scene s;
  Mesh mesh;
  mesh.primitives.push_back(make_uv_sphere(1.0f, 24, 12));
  const std::int32_t mi = s.add_mesh(std::move(mesh));
  std::vector<LocalTransform> ts(5);
  ts[1].rotation = glm::angleAxis(0.7f, glm::normalize(glm::vec3(1, 2, 3)));
  ts[1].scale = glm::vec3(2.5f);
  ts[1].translation = glm::vec3(10, 0, 0);
  ts[2].scale = glm::vec3(-1.5f, 1.5f, 1.5f);  // mirror
  ts[2].translation = glm::vec3(0, 10, 0);
  ts[3].rotation = glm::angleAxis(2.0f, glm::normalize(glm::vec3(0, 1, 1)));
  ts[3].scale = glm::vec3(0.3f, 0.3f, -0.3f);  // rotated mirror
  ts[3].translation = glm::vec3(0, 0, 10);
  ts[4].scale = glm::vec3(1.0f, 3.0f, 0.5f);  // non-uniform: recomputed from world triangles
  ts[4].translation = glm::vec3(-10, 0, 0);
  for (const LocalTransform& t : ts) (void)s.graph.add_node(invalid_node, "", t, mi);
  s.graph.update();
  const Culler c = Culler::build(s, CullerConfig{});
  ASSERT_EQ(c.object_count(), ts.size());
  const Primitive& prim = s.meshes[0].primitives[0];
  const auto [first0, count0] = c.object_clusters(0);
  ASSERT_GT(count0, 1u);
  std::size_t backfacing_tests = 0;
  for (std::uint32_t o = 0; o < c.object_count(); ++o) {
    const auto [first, count] = c.object_clusters(o);
    ASSERT_EQ(count, count0) << "object " << o;
    const glm::mat4 w = s.graph.world(c.object_node(o));
    const bool mirror = glm::determinant(glm::mat3(w)) < 0.0f;
    for (std::uint32_t t = 0; t < prim.triangle_count(); ++t) {
      const std::uint32_t k = c.cluster_of_triangle(o, 0, t);
      ASSERT_EQ(k - first, c.cluster_of_triangle(0, 0, t) - first0) << "instances share meshlets";
      const ClusterInfo& ci = c.cluster(k);
      glm::dvec3 v[3];
      for (int j = 0; j < 3; ++j) v[j] = world_vertex(w, prim.positions[prim.indices[3 * t + j]]);
      if (mirror) std::swap(v[1], v[2]);
      // The culler transforms in float: allow its rounding.
      const glm::vec3 pad = 1e-5f * (glm::abs(ci.aabb.min) + glm::abs(ci.aabb.max) + glm::vec3(1.0f));
      const Aabb padded{ci.aabb.min - pad, ci.aabb.max + pad};
      for (const glm::dvec3& q : v) {
        EXPECT_TRUE(contains(padded, glm::vec3(q))) << "object " << o << " cluster " << k;
        EXPECT_LE(glm::length(q - glm::dvec3(ci.sphere.center)), double(ci.sphere.radius) * (1 + 1e-5));
      }
      const glm::dvec3 n = glm::cross(v[1] - v[0], v[2] - v[0]);
      if (!ci.backface_safe || !(ci.cone_cutoff < 1.0f)) continue;
      // Eyes around the cluster, from near to far.
      for (int e = 0; e < 64; ++e) {
        const double a = 0.7 * e, b = 0.31 * e, r = 1.5 + 0.5 * (e % 9);
        const glm::dvec3 eye =
            glm::dvec3(ci.sphere.center) +
            glm::dvec3(ci.sphere.radius) * r *
                glm::dvec3(std::cos(a) * std::cos(b), std::sin(b), std::sin(a) * std::cos(b));
        const glm::dvec3 d = glm::dvec3(ci.cone_apex) - eye;
        // The backface stage's test, margin included.
        if (glm::dot(d, glm::dvec3(ci.cone_axis)) < (double(ci.cone_cutoff) + 1e-3) * glm::length(d))
          continue;
        ++backfacing_tests;
        EXPECT_LE(glm::dot(eye - v[0], n), 1e-6 * glm::length(n) * glm::length(eye - v[0]))
            << "object " << o << " cluster " << k << " triangle " << t << " faces the eye";
      }
    }
  }
  EXPECT_GT(backfacing_tests, 1000u);
}

}  // namespace
}  // namespace cullkit
