// Occlusion culling of moving objects against the Embree oracle: a city whose objects move frame
// after frame (gen:...,moving=F) through the engine object API (set_world, update), the oracle
// following the same scene (VisibilityOracle::update). With the loose octree and quadtree, the
// KD-tree and the BSP the occlusion stage walks the tree front to back and prunes hidden nodes
// (the KD-tree and BSP keep moved objects' stale entries and test them beside the tree); with the
// BVH, its stamped static tree. No structure culls an object the oracle sees, and each culls a
// real share of the hidden ones; each tree walk culls about as many as its per-unit path.
#include <cullkit/oracle/visibility_oracle.hpp>
#include <cullkit/scene/open_scene.hpp>
#include <cullkit/scene/scene_motion.hpp>

#include <gtest/gtest.h>

#include <test_data.hpp>

#include <string>
#include <vector>

namespace cullkit {
namespace {

struct Tally {
  std::uint64_t hidden{0};  // frustum survivors the oracle does not see, summed over views
  std::uint64_t culled{0};  // of the objects culled by the occlusion stage
};

Tally run(CullStructure structure, bool hierarchical, const char* spec, int frames) {
  SCOPED_TRACE(std::string(to_string(structure)) + (hierarchical ? " hierarchical " : " per-unit ") + spec);
  Scene scene = open_scene(spec);
  const SceneMotion motion = generate_motion(scene, motion_params(spec));
  EXPECT_FALSE(motion.nodes.empty());
  CullerConfig cfg;
  cfg.structure = structure;
  cfg.stages = CullStage::frustum | CullStage::occlusion;
  cfg.occlusion.hierarchical = hierarchical;
  cfg.occlusion.futile_frames = 0;  // every frame runs the stage
  Culler culler = Culler::build(scene, cfg);
  CullContext ctx = culler.make_context();
  VisibilityOracle oracle(scene, culler);
  RandomViewParams rp;
  rp.count = 6;
  rp.width = 96;
  rp.height = 64;
  std::vector<CullReason> objects(culler.object_count()), clusters(culler.cluster_count());
  std::vector<std::uint8_t> seen(culler.object_count()), seen_clusters(culler.cluster_count());
  VisibilityImage image;
  Tally r;
  for (int frame = 0; frame < frames; ++frame) {
    if (frame > 0) {
      motion.apply(scene.graph, 0.5 * frame);
      scene.graph.update();
      for (const NodeId n : motion.nodes) {
        const std::uint32_t o = culler.object_of_node(n);
        if (o != 0xffffffffu) {
          EXPECT_EQ(culler.set_world(o, scene.graph.world(n)), ObjectStatus::ok);
        }
      }
      (void)culler.update();
      oracle.update(culler);
    }
    rp.seed = 100u + static_cast<std::uint64_t>(frame);
    for (const View& view : random_views(scene, rp)) {
      EXPECT_EQ(culler.cull(view, ctx, {objects, clusters}), CullStatus::ok);
      EXPECT_TRUE(oracle.render(view, image));
      const VisibilityComparison cmp = oracle.compare(image, {objects, clusters});
      EXPECT_EQ(cmp.false_culls, 0u) << "frame " << frame;
      EXPECT_EQ(cmp.cluster_false_culls, 0u) << "frame " << frame;
      oracle.visible_sets(image, seen, seen_clusters);
      for (std::size_t o = 0; o < objects.size(); ++o) {
        if (objects[o] == CullReason::frustum || seen[o] != 0) continue;
        ++r.hidden;
        r.culled += objects[o] == CullReason::occlusion;
      }
    }
  }
  return r;
}

TEST(VisibilityMovingOcclusion, EveryTreeStaysConservativeAndCulls) {
  const int frames = 12 / test::sanitizer_divisor() + 2;
  const char* spec = "gen:city:n=2500,seed=6,moving=0.3";
  for (const CullStructure s : {CullStructure::octree, CullStructure::quadtree, CullStructure::kdtree,
                                CullStructure::bsp, CullStructure::bvh}) {
    const Tally walk = run(s, true, spec, frames);
    EXPECT_GT(walk.hidden, 1000u) << to_string(s);
    EXPECT_GT(walk.culled, walk.hidden / 2) << to_string(s);
    if (s == CullStructure::bvh) continue;
    const Tally each = run(s, false, spec, frames);
    EXPECT_GE(walk.culled, each.culled * 95 / 100)
        << to_string(s) << ": walk " << walk.culled << " per-unit " << each.culled << " of " << walk.hidden;
  }
}

}  // namespace
}  // namespace cullkit
