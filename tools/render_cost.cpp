// Kept set against whole scene draw times (render_cost.hpp).
#include "render_cost.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

namespace cullkit::cli {

ClusterDrawList::ClusterDrawList(const Scene& scene, const Culler& culler) {
  objects.resize(culler.object_count());
  for (std::uint32_t i = 0; i < culler.object_count(); ++i) {
    if (culler.object_clusters(i).second == 0) continue;
    const std::int32_t m = scene.graph.mesh(culler.object_node(i));
    if (m < 0 || static_cast<std::size_t>(m) >= scene.meshes.size()) continue;
    const auto& prims = scene.meshes[static_cast<std::size_t>(m)].primitives;
    objects[i].resize(prims.size());
    for (std::uint32_t p = 0; p < prims.size(); ++p) {
      const Primitive& prim = prims[p];
      std::vector<std::pair<std::uint32_t, std::uint32_t>> order;  // (cluster, triangle)
      order.reserve(prim.triangle_count());
      for (std::uint32_t t = 0; t < prim.triangle_count(); ++t)
        order.emplace_back(culler.cluster_of_triangle(i, p, t), t);
      std::stable_sort(order.begin(), order.end(),
                       [](const auto& a, const auto& b) { return a.first < b.first; });
      Prim& out = objects[i][p];
      out.indices.reserve(3 * order.size());
      for (const auto& [c, t] : order) {
        if (out.ranges.empty() || out.ranges.back().cluster != c) {
          out.ranges.push_back(Range{c, static_cast<std::uint32_t>(out.indices.size()), 0});
        }
        out.indices.insert(out.indices.end(), prim.indices.begin() + 3 * t, prim.indices.begin() + 3 * t + 3);
        out.ranges.back().count += 3;
      }
    }
  }
}

double timed_shaded_draw(Renderer& r, Framebuffer& fb, const Scene& scene, const Culler& culler,
                         ClusterDrawList* list, std::span<const CullReason> objects,
                         std::span<const CullReason> clusters, const Camera& cam) {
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
    const auto& prims = scene.meshes[static_cast<std::size_t>(m)].primitives;
    const bool by_cluster = !all && list != nullptr && i < list->objects.size() &&
                            list->objects[i].size() == prims.size() && !clusters.empty();
    for (std::size_t p = 0; p < prims.size(); ++p) {
      const Primitive& prim = prims[p];
      d.material.diffuse = glm::vec3(prim.base_color);
      d.cull = prim.double_sided ? CullMode::none : CullMode::back;
      if (!by_cluster) {
        (void)r.draw(MeshView{prim.positions, prim.normals, prim.indices}, d);
        continue;
      }
      // The visible clusters' triangles gathered into one index buffer, one draw per primitive
      // (the renderer transforms a draw's whole vertex array, so per-cluster draws would not
      // measure what culling saves). The gathering is part of the timed cost.
      const ClusterDrawList::Prim& cp = list->objects[i][p];
      std::vector<std::uint32_t>& gathered = list->scratch;
      gathered.clear();
      for (const ClusterDrawList::Range& range : cp.ranges) {
        if (range.cluster < clusters.size() && clusters[range.cluster] != CullReason::visible) continue;
        gathered.insert(gathered.end(), cp.indices.begin() + range.first,
                        cp.indices.begin() + range.first + range.count);
      }
      if (!gathered.empty()) (void)r.draw(MeshView{prim.positions, prim.normals, gathered}, d);
    }
  }
  (void)r.end();
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

double RenderCost::saved() const noexcept {
  return all_ms > 0.0 ? 1.0 - kept_ms / all_ms : NAN;
}

RenderCost measure_render_cost(const Scene& scene, const Culler& culler, std::span<const CullReason> objects,
                               std::span<const CullReason> clusters, const Camera& camera, int width,
                               int height, int samples) {
  Renderer r(RendererOptions{samples, 0});
  Framebuffer fb(width, height, true, true);
  ClusterDrawList list(scene, culler);
  const auto median3 = [&](std::span<const CullReason> set) {
    // warm-up: bins and buffers grow once
    (void)timed_shaded_draw(r, fb, scene, culler, &list, set, clusters, camera);
    std::array<double, 3> t{};
    for (double& v : t) v = timed_shaded_draw(r, fb, scene, culler, &list, set, clusters, camera);
    std::sort(t.begin(), t.end());
    return t[1];
  };
  RenderCost c;
  c.kept_ms = median3(objects);
  c.all_ms = median3({});
  return c;
}

}  // namespace cullkit::cli
