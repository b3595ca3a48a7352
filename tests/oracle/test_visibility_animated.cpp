// Animated oracle flights: the Embree oracle follows a moving scene (EmbreeScene::update()
// refits its geometry; a changed layout is refused), and over the whole animation of the shared
// RecursiveSkeletons scene (84 skinned meshes), at 30 steps, every structure and stage of the
// standard sweep culls nothing the oracle sees (objects and clusters). The culler is rebuilt per
// frame; the oracle is built once and updated.
#include <cullkit/oracle/embree_scene.hpp>
#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/mesh_generators.hpp>

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <filesystem>
#include <stdexcept>

#include "test_visibility_common.hpp"

namespace cullkit {
namespace {

Scene one_triangle() {
  Scene s;
  Mesh m;
  Primitive p;
  p.positions = {{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}};
  p.indices = {0, 1, 2};
  m.primitives.push_back(p);
  const std::int32_t id = s.add_mesh(std::move(m));
  (void)s.graph.add_node(invalid_node, "tri", LocalTransform{}, id);
  s.graph.update();
  return s;
}

TEST(EmbreeSceneUpdate, FollowsMovedNodesAndDeformedVertices) {
  Scene s = one_triangle();
  EmbreeScene oracle = EmbreeScene::from_scene(s);
  Ray down{{0, 0, 5}, {0, 0, -1}, 0.0f, 100.0f};
  Ray moved{{10, 0, 5}, {0, 0, -1}, 0.0f, 100.0f};
  EXPECT_TRUE(oracle.intersect(down).hit());
  EXPECT_FALSE(oracle.intersect(moved).hit());
  LocalTransform l;
  l.translation = {10, 0, 0};
  s.graph.set_local(0, l);
  EXPECT_THROW(oracle.update(s), std::invalid_argument);  // graph not updated yet
  s.graph.update();
  oracle.update(s);
  EXPECT_FALSE(oracle.intersect(down).hit());
  const OracleHit h = oracle.intersect(moved);
  ASSERT_TRUE(h.hit());
  EXPECT_NEAR(h.t, 5.0f, 1e-5f);
  // A deformed vertex (rewritten positions, same triangle): the hit distance follows.
  s.meshes[0].primitives[0].positions = {{-1, -1, 2}, {1, -1, 2}, {0, 1, 2}};
  oracle.update(s);
  EXPECT_NEAR(oracle.intersect(moved).t, 3.0f, 1e-5f);
  // A new instance changes the triangle ids: refused, the old geometry stays.
  (void)s.graph.add_node(invalid_node, "second", LocalTransform{}, 0);
  s.graph.update();
  EXPECT_THROW(oracle.update(s), std::invalid_argument);
  EXPECT_NEAR(oracle.intersect(moved).t, 3.0f, 1e-5f);
}

TEST(VisibilityAnimated, RecursiveSkeletonsWholeAnimationNoFalseCulls) {
  CULLKIT_REQUIRE_SHARED_DATA(data);
  const auto file = data / "scenes" / "RecursiveSkeletons" / "RecursiveSkeletons.glb";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not found";
  Scene scene = load_gltf(file);
  ASSERT_FALSE(scene.animation.animations.empty());
  const std::vector<test::SweepCase> cases = test::standard_cases(false);
  const int steps = 30;
  const double t0 = scene.animation.start_time(), t1 = scene.animation.end_time();
  ASSERT_EQ(animate(scene, t0), AnimateStatus::ok);
  Culler first = Culler::build(scene, cases.front().config);
  VisibilityOracle oracle(scene, first);
  const std::size_t views = 8 / static_cast<std::size_t>(test::sanitizer_divisor() > 1 ? 4 : 1);
  std::uint64_t runs = 0, false_culls = 0, visible = 0;
  VisibilityImage image;
  for (int f = 0; f < steps; ++f) {
    const double t = t0 + (t1 - t0) * f / (steps - 1);
    ASSERT_EQ(animate(scene, t), AnimateStatus::ok);
    std::vector<Culler> cullers;
    for (const test::SweepCase& c : cases) cullers.push_back(Culler::build(scene, c.config));
    oracle.update(cullers.front());
    RandomViewParams rp;
    rp.count = views;
    rp.seed = 100 + static_cast<std::uint64_t>(f);
    const std::vector<View> vs = random_views(scene, rp);
    std::vector<CullReason> objects(cullers.front().object_count()),
        clusters(cullers.front().cluster_count());
    for (std::size_t v = 0; v < vs.size(); ++v) {
      ASSERT_TRUE(oracle.render(vs[v], image));
      for (std::size_t c = 0; c < cases.size(); ++c) {
        CullContext ctx = cullers[c].make_context();
        ASSERT_EQ(cullers[c].cull(vs[v], ctx, {objects, clusters}), CullStatus::ok);
        const VisibilityComparison cmp = oracle.compare(image, {objects, clusters});
        EXPECT_EQ(cmp.false_culls + cmp.cluster_false_culls, 0u)
            << cases[c].label << " frame " << f << " (t " << t << ") view " << v;
        false_culls += cmp.false_culls + cmp.cluster_false_culls;
        visible += cmp.oracle_visible;
        ++runs;
      }
    }
  }
  std::printf(
      "[animated] RecursiveSkeletons: %d frames, %llu view-case runs, %llu visible objects, %llu false "
      "culls\n",
      steps, static_cast<unsigned long long>(runs), static_cast<unsigned long long>(visible),
      static_cast<unsigned long long>(false_culls));
  EXPECT_GT(visible, 0u);
}

}  // namespace
}  // namespace cullkit
