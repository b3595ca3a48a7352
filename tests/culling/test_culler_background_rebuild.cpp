// The BVH's background rebuild (CullerConfig::background_rebuild): full rebuilds run on a worker
// over a snapshot while update() keeps refitting and culling the old trees, and the new tree is
// swapped in with the moves, adds and removes made since the snapshot. Every frame, while
// rebuilds are in flight and at their swaps, the BVH's results equal a brute-force cull (a flat
// Culler given the same objects and matrices), no removed id is reported, and ids are never
// handed out twice. Also: destroying or moving a Culler with a rebuild in flight.
#include <cullkit/culling/culler.hpp>
#include <cullkit/raster/camera.hpp>
#include <cullkit/scene/open_scene.hpp>

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>
#include <test_data.hpp>
#include "look_view.hpp"

#include <chrono>
#include <random>
#include <thread>
#include <vector>

namespace cullkit {
namespace {

View random_view(std::mt19937& rng, const Aabb& bounds) {
  const RandomLook l = random_look(rng, bounds);
  return random_look_view(l, glm::radians(60.0f), 0.5f, l.diag, 1280, 720);
}

// Moves a fifth of the objects to random places every frame (the static tree degrades past the
// rebuild factor within a few frames), removes and adds a few, and checks every frame against a
// flat Culler created afresh over the same objects.
TEST(CullerBackgroundRebuild, ResultsEqualBruteForceWhileRebuildsAreInFlight) {
  Scene scene = open_scene("gen:city:n=4000,seed=3");
  CullerConfig cfg;
  cfg.clusters.enabled = false;
  cfg.background_rebuild = true;
  Culler bvh = Culler::build(scene, cfg);
  CullContext ctx = bvh.make_context();
  std::vector<char> live;
  std::vector<Aabb> local;
  std::vector<glm::mat4> world;
  for (std::uint32_t o = 0; o < bvh.object_count(); ++o) {
    const NodeId n = bvh.object_node(o);
    live.push_back(1);
    local.push_back(scene.graph.mesh_bounds(scene.graph.mesh(n)).aabb);
    world.push_back(scene.graph.world(n));
  }
  const Aabb bounds = compute_stats(scene).bounds;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  const auto random_place = [&] {
    const glm::vec3 at = bounds.min + glm::vec3(u01(rng), u01(rng), u01(rng)) * (bounds.max - bounds.min);
    return glm::translate(glm::mat4(1.0f), at) *
           glm::rotate(glm::mat4(1.0f), 6.28f * u01(rng), glm::vec3(0, 1, 0));
  };
  std::vector<CullReason> got, ref;
  std::size_t in_flight = 0, swaps = 0, visible_total = 0, moved_while_in_flight = 0;
  bool last_in_flight = false;
  const int frames = 120 / test::sanitizer_divisor();
  for (int frame = 1; frame <= frames; ++frame) {
    // A rebuild in flight since the last update() is swapped in by the next one, after this
    // frame's moves (which it must then bring into the new tree). Every 10th frame first waits
    // for the worker instead (update() with nothing pending swaps), since a loaded machine may
    // otherwise keep one build in flight through the whole run.
    bool flying = last_in_flight;
    if (frame % 10 == 0) {
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
      UpdateStats pre = bvh.update();
      swaps += pre.rebuilt ? 1 : 0;
      while (pre.rebuild_in_flight && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        pre = bvh.update();
        swaps += pre.rebuilt ? 1 : 0;
      }
      flying = pre.rebuild_in_flight;
    }
    const auto n = static_cast<std::uint32_t>(live.size());
    for (std::uint32_t o = 0; o < n; ++o) {
      if (!live[o] || u01(rng) > 0.2f) continue;
      world[o] = random_place();
      ASSERT_EQ(bvh.set_world(o, world[o]), ObjectStatus::ok);
      moved_while_in_flight += flying ? 1 : 0;
    }
    for (int r = 0; r < 5; ++r) {
      const auto o = static_cast<std::uint32_t>(u01(rng) * static_cast<float>(n - 1));
      if (!live[o]) continue;
      ASSERT_EQ(bvh.remove_object(o), ObjectStatus::ok);
      live[o] = 0;
    }
    for (int a = 0; a < 5; ++a) {
      ObjectDesc d;
      d.local_bounds = Aabb{glm::vec3(-3.0f), glm::vec3(3.0f)};
      d.world = random_place();
      d.triangles = 12;
      ObjectId id = no_object;
      ASSERT_EQ(bvh.add_object(d, id), ObjectStatus::ok);
      if (id >= live.size()) {
        live.resize(id + 1, 0);
        local.resize(id + 1);
        world.resize(id + 1);
      }
      ASSERT_FALSE(live[id]) << "a live id was handed out again";
      live[id] = 1;
      local[id] = d.local_bounds;
      world[id] = d.world;
    }
    const UpdateStats us = bvh.update();
    last_in_flight = us.rebuild_in_flight;
    in_flight += us.rebuild_in_flight ? 1 : 0;
    swaps += us.rebuilt ? 1 : 0;
    // Brute force: a flat culler over the current objects, created afresh.
    Culler brute = Culler::create([] {
      CullerConfig f;
      f.structure = CullStructure::flat;
      return f;
    }());
    std::vector<ObjectId> brute_of(live.size(), no_object);
    for (std::uint32_t o = 0; o < live.size(); ++o) {
      if (!live[o]) continue;
      ObjectDesc d;
      d.local_bounds = local[o];
      d.world = world[o];
      ASSERT_EQ(brute.add_object(d, brute_of[o]), ObjectStatus::ok);
    }
    (void)brute.update();
    CullContext brute_ctx = brute.make_context();
    for (int v = 0; v < 3; ++v) {
      const View view = random_view(rng, bounds);
      got.assign(bvh.object_count(), CullReason::visible);
      ref.assign(brute.object_count(), CullReason::visible);
      ASSERT_EQ(bvh.cull(view, ctx, {got, {}}), CullStatus::ok);
      ASSERT_EQ(brute.cull(view, brute_ctx, {ref, {}}), CullStatus::ok);
      for (std::uint32_t o = 0; o < live.size(); ++o) {
        const bool kept = got[o] == CullReason::visible;
        if (!live[o]) {
          ASSERT_FALSE(kept) << "removed object " << o << " reported visible, frame " << frame;
          continue;
        }
        const bool expect = ref[brute_of[o]] == CullReason::visible;
        visible_total += expect;
        ASSERT_EQ(kept, expect) << "object " << o << " frame " << frame << (kept ? " kept" : " culled")
                                << " against brute force (rebuild in flight: " << us.rebuild_in_flight << ")";
      }
    }
  }
  EXPECT_GT(visible_total, 0u) << "vacuous: the views saw nothing";
  EXPECT_GE(swaps, 2u) << "no rebuild was swapped in";
  EXPECT_GT(in_flight, 0u) << "no update saw a rebuild in flight";
  EXPECT_GT(moved_while_in_flight, 0u) << "nothing moved between a snapshot and its swap";
}

// A Culler destroyed or moved while its worker builds: the destructor waits for the worker (the
// sanitizer tree checks that nothing is touched after free), and a moved Culler swaps in as usual.
TEST(CullerBackgroundRebuild, DestroyOrMoveWithARebuildInFlight) {
  Scene scene = open_scene("gen:city:n=3000,seed=4");
  CullerConfig cfg;
  cfg.clusters.enabled = false;
  cfg.background_rebuild = true;
  const Aabb bounds = compute_stats(scene).bounds;
  for (int variant = 0; variant < 2; ++variant) {
    Culler c = Culler::build(scene, cfg);
    // Removing more than 1/16 of the static tree's slots asks for a full rebuild.
    for (std::uint32_t o = 0; o < c.object_count(); o += 8) ASSERT_EQ(c.remove_object(o), ObjectStatus::ok);
    UpdateStats us = c.update();
    ASSERT_TRUE(us.rebuild_in_flight);
    EXPECT_FALSE(us.rebuilt);
    if (variant == 0) continue;  // destroyed with the build in flight
    Culler moved = std::move(c);
    CullContext ctx = moved.make_context();
    std::vector<CullReason> out(moved.object_count());
    std::mt19937 rng(7);
    int updates = 0;
    do {
      ASSERT_EQ(moved.set_world(1, glm::translate(glm::mat4(1.0f), glm::vec3(0.0f, 0.1f * updates, 0.0f)) *
                                       moved.object_world(1)),
                ObjectStatus::ok);
      us = moved.update();
      ASSERT_EQ(moved.cull(random_view(rng, bounds), ctx, {out, {}}), CullStatus::ok);
      ++updates;
    } while (!us.rebuilt && updates < 100000);
    EXPECT_TRUE(us.rebuilt);
    EXPECT_FALSE(us.rebuild_in_flight);
    for (std::uint32_t o = 0; o < out.size(); o += 8)
      EXPECT_EQ(out[o], CullReason::frustum) << "removed " << o;
  }
}

}  // namespace
}  // namespace cullkit
