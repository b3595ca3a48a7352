// Regression: a mesh mixing a clustered (large) primitive with a small unclustered one. The object
// used to be culled when every cluster of the large primitive was outside the frustum, although the
// small primitive (outside every cluster) was in view: LowPolyTerrain and SubpassSceneOpaque false
// culls. Now every primitive of a clustered mesh is clustered, so each triangle has a cluster.
#include <cullkit/culling/culler.hpp>
#include <cullkit/oracle/visibility_oracle.hpp>
#include <cullkit/raster/camera.hpp>
#include <cullkit/scene/mesh_generators.hpp>
#include <cullkit/scene/scene.hpp>

#include <gtest/gtest.h>

namespace cullkit {
namespace {

// One node whose mesh has a large sphere far along +x (clustered) and a small box at the origin.
Scene mixed_scene() {
  Scene scene;
  Mesh mesh;
  Primitive far_sphere = make_uv_sphere(1.0f, 32, 16);
  for (glm::vec3& p : far_sphere.positions) p.x += 100.0f;
  Primitive near_box = make_box(glm::vec3(0.5f));
  mesh.primitives.push_back(std::move(far_sphere));
  mesh.primitives.push_back(std::move(near_box));
  const std::int32_t m = scene.add_mesh(std::move(mesh));
  (void)scene.graph.add_node(invalid_node, "mixed", LocalTransform{}, m);
  scene.graph.update();
  return scene;
}

TEST(VisibilityMixedPrimitives, SmallPrimitiveInViewKeepsItsObject) {
  const Scene scene = mixed_scene();
  ASSERT_GE(scene.meshes[0].primitives[0].triangle_count(), CullerConfig{}.clusters.min_triangles);
  ASSERT_LT(scene.meshes[0].primitives[1].triangle_count(), CullerConfig{}.clusters.min_triangles);
  const View view = make_view(look_at_matrix(glm::vec3(0, 0, 5), glm::vec3(0), glm::vec3(0, 1, 0)),
                              perspective_matrix(glm::radians(60.0f), 4.0f / 3.0f, 0.1f, 50.0f), 64, 48);
  for (const CullStructure structure : {CullStructure::flat, CullStructure::graph, CullStructure::bvh}) {
    CullerConfig config;
    config.stages = CullStage::frustum;
    config.structure = structure;
    const Culler culler = Culler::build(scene, config);
    ASSERT_EQ(culler.object_count(), 1u);
    ASSERT_GT(culler.object_clusters(0).second, 0u) << "the large primitive must be clustered";
    // Every triangle of a clustered object lies in a cluster (the box's too).
    for (std::uint32_t p = 0; p < 2; ++p) {
      for (std::uint32_t t = 0; t < scene.meshes[0].primitives[p].triangle_count(); ++t) {
        EXPECT_NE(culler.cluster_of_triangle(0, p, t), 0xffffffffu) << "primitive " << p << " triangle " << t;
      }
    }
    CullContext context = culler.make_context();
    std::vector<CullReason> objects(culler.object_count());
    std::vector<CullReason> clusters(culler.cluster_count());
    ASSERT_EQ(culler.cull(view, context, {objects, clusters}), CullStatus::ok);
    EXPECT_EQ(objects[0], CullReason::visible);
    const VisibilityOracle oracle(scene, culler);
    VisibilityImage image;
    ASSERT_TRUE(oracle.render(view, image));
    const VisibilityComparison cmp = oracle.compare(image, {objects, clusters});
    EXPECT_EQ(cmp.oracle_visible, 1u);
    EXPECT_EQ(cmp.false_culls, 0u);
    EXPECT_EQ(cmp.cluster_false_culls, 0u);
  }
}

}  // namespace
}  // namespace cullkit
