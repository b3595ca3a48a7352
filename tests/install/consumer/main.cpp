// A tiny engine-side program on the whole package: open a generated scene through open_scene()
// (cullkit::gltf), check its bounds enclose every instance, cull one view.
#include <cullkit/culling/culler.hpp>
#include <cullkit/raster/camera.hpp>
#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/open_scene.hpp>

#include <cstdio>
#include <vector>

int main() {
  const cullkit::Scene scene = cullkit::open_scene("gen:city:n=100,seed=1");
  const cullkit::SceneStats stats = cullkit::compute_stats(scene);
  if (stats.mesh_nodes < 100 || stats.bounds.empty()) return 1;
  const cullkit::Culler culler = cullkit::Culler::build(scene, cullkit::CullerConfig{});
  cullkit::CullContext ctx = culler.make_context();
  std::vector<cullkit::CullReason> objects(culler.object_count());
  const glm::vec3 c = stats.bounds.center();
  const cullkit::View view =
      cullkit::make_view(cullkit::look_at_matrix(c + glm::vec3(0, 200, 1), c, glm::vec3(0, 1, 0)),
                         cullkit::perspective_matrix(1.0f, 1.0f, 0.5f, 1000.0f), 64, 64);
  if (culler.cull(view, ctx, {objects, {}}) != cullkit::CullStatus::ok) return 2;
  std::printf("city: %zu mesh nodes, %zu triangles\n", stats.mesh_nodes, stats.scene_triangles);
  return 0;
}
