// An engine-side program on the culling component alone: a generated city (no glTF), one Culler,
// one view, the visible ids as a span.
#include <cullkit/culling/culler.hpp>
#include <cullkit/raster/camera.hpp>
#include <cullkit/scene/scene_generators.hpp>

#include <cstdint>
#include <cstdio>
#include <vector>

int main() {
  cullkit::CityParams params;
  params.objects = 200;
  const cullkit::Scene scene = cullkit::generate_city(params);
  const cullkit::Culler culler = cullkit::Culler::build(scene, cullkit::CullerConfig{});
  cullkit::CullContext ctx = culler.make_context();
  std::vector<cullkit::CullReason> objects(culler.object_count());
  std::vector<std::uint32_t> ids(culler.object_count());
  std::size_t visible = 0;
  const glm::vec3 c = cullkit::compute_stats(scene).bounds.center();
  const cullkit::View view = cullkit::make_view(
      cullkit::look_at_matrix(c + glm::vec3(0, 5, 0), c + glm::vec3(100, 0, 0), glm::vec3(0, 1, 0)),
      cullkit::perspective_matrix(1.0f, 1.0f, 0.5f, 1000.0f), 64, 64);
  if (culler.cull(view, ctx, {objects, {}, ids, &visible}) != cullkit::CullStatus::ok) return 1;
  if (visible == 0 || visible >= culler.object_count()) return 2;
  std::printf("culling only: %zu of %zu objects visible\n", visible, culler.object_count());
  return 0;
}
