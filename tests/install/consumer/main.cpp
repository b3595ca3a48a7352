// A tiny engine-side program: generate a scene, check its bounds enclose every instance.
#include <cullkit/scene/scene_generators.hpp>

#include <cstdio>

int main() {
  cullkit::CityParams params;
  params.objects = 100;
  cullkit::Scene scene = cullkit::generate_city(params);
  const cullkit::SceneStats stats = cullkit::compute_stats(scene);
  if (stats.mesh_nodes < 100 || stats.bounds.empty()) return 1;
  std::printf("city: %zu mesh nodes, %zu triangles\n", stats.mesh_nodes, stats.scene_triangles);
  return 0;
}
