#pragma once
// Benchmark support (not installed): one shaded draw of every mesh instance of a scene, as the
// shaded-frame benchmarks issue it.
#include <cullkit/raster/renderer.hpp>
#include <cullkit/scene/scene.hpp>

#include <glm/glm.hpp>

#include <span>

namespace cullkit::bench {

/// Draws every instance in `instances` between the caller's begin() and end(): its world
/// matrix, back faces culled unless the primitive is double-sided, the primitive's base colour
/// as diffuse; `adjust(primitive, material)` then sets whatever else the benchmark shades with.
template <class Adjust>
void draw_scene(Renderer& r, const Scene& scene, std::span<const NodeId> instances, Adjust&& adjust) {
  for (NodeId n : instances) {
    const Mesh& mesh = scene.meshes[static_cast<std::size_t>(scene.graph.mesh(n))];
    for (const Primitive& p : mesh.primitives) {
      DrawOptions o;
      o.model = scene.graph.world(n);
      o.cull = p.double_sided ? CullMode::none : CullMode::back;
      o.material.diffuse = glm::vec3(p.base_color);
      adjust(p, o.material);
      (void)r.draw({p.positions, p.normals, p.indices}, o);
    }
  }
}

}  // namespace cullkit::bench
