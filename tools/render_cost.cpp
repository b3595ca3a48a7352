// Kept set against whole scene draw times (render_cost.hpp).
#include "render_cost.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

namespace cullkit::cli {

double timed_shaded_draw(Renderer& r, Framebuffer& fb, const Scene& scene, const Culler& culler,
                         std::span<const CullReason> objects, const Camera& cam) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  fb.clear_color(glm::vec4(0.0f, 0.0f, 0.0f, 1.0f));
  fb.clear_depth(far_depth(cam.depth_convention()));
  std::array<Light, 1> light{};
  light[0].kind = Light::Kind::directional;
  light[0].direction = glm::normalize(glm::vec3(-0.4f, -1.0f, -0.3f));
  Lighting lighting;
  lighting.lights = light;
  if (r.begin(fb, cam, lighting) != RasterStatus::ok) return NAN;
  const bool all = objects.empty();
  for (std::uint32_t i = 0; i < culler.object_count(); ++i) {
    if (!all && (i >= objects.size() || objects[i] != CullReason::visible)) continue;
    const NodeId node = culler.object_node(i);
    const std::int32_t m = scene.graph.mesh(node);
    if (m < 0 || static_cast<std::size_t>(m) >= scene.meshes.size()) continue;
    DrawOptions d;
    d.model = scene.graph.world(node);
    d.shading = ShadingModel::flat;
    for (const Primitive& p : scene.meshes[static_cast<std::size_t>(m)].primitives) {
      d.material.diffuse = glm::vec3(p.base_color);
      d.cull = p.double_sided ? CullMode::none : CullMode::back;
      (void)r.draw(MeshView{p.positions, p.normals, p.indices}, d);
    }
  }
  (void)r.end();
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

double RenderCost::saved() const noexcept {
  return all_ms > 0.0 ? 1.0 - kept_ms / all_ms : NAN;
}

RenderCost measure_render_cost(const Scene& scene, const Culler& culler, std::span<const CullReason> objects,
                               const Camera& camera, int width, int height, int samples) {
  Renderer r(RendererOptions{samples, 0});
  Framebuffer fb(width, height, true, true);
  const auto median3 = [&](std::span<const CullReason> set) {
    (void)timed_shaded_draw(r, fb, scene, culler, set, camera);  // warm-up: bins and buffers grow once
    std::array<double, 3> t{};
    for (double& v : t) v = timed_shaded_draw(r, fb, scene, culler, set, camera);
    std::sort(t.begin(), t.end());
    return t[1];
  };
  RenderCost c;
  c.kept_ms = median3(objects);
  c.all_ms = median3({});
  return c;
}

}  // namespace cullkit::cli
