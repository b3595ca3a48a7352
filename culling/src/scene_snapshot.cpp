// The Culler's copy of its scene's meshes: the occlusion stage draws occluders from these
// triangles, so a scene moved, changed or destroyed after build never reaches a cull.
#include "culler_impl.hpp"

namespace cullkit::detail {
namespace {

template <class T>
std::size_t vector_bytes(const std::vector<T>& v) noexcept {
  return v.capacity() * sizeof(T);
}

}  // namespace

void take_snapshot(const Scene& scene, bool occlusion, SceneSnapshot& out) {
  Scene& s = out.scene;
  if (!occlusion) return;
  // World matrices are the culler's own (CullUnits::world, moved by set_world()): only the
  // meshes are copied.
  s.meshes.clear();
  s.meshes.resize(scene.meshes.size());
  for (std::size_t m = 0; m < scene.meshes.size(); ++m) {
    const Mesh& from = scene.meshes[m];
    Mesh& to = s.meshes[m];
    to.primitives.resize(from.primitives.size());
    for (std::size_t p = 0; p < from.primitives.size(); ++p) {
      const Primitive& a = from.primitives[p];
      Primitive& b = to.primitives[p];
      b.positions = a.positions;
      b.indices = a.indices;
      b.material = a.material;
      b.double_sided = a.double_sided;
      b.base_color = a.base_color;
      b.closed = a.closed;
      b.backface_safe = a.backface_safe;
      b.solid = a.solid;
    }
  }
}

std::size_t SceneSnapshot::capacity_bytes() const noexcept {
  std::size_t bytes = scene.graph.capacity_bytes() + vector_bytes(scene.meshes);
  for (const Mesh& m : scene.meshes) {
    bytes += vector_bytes(m.primitives);
    for (const Primitive& p : m.primitives) bytes += vector_bytes(p.positions) + vector_bytes(p.indices);
  }
  return bytes;
}

}  // namespace cullkit::detail
