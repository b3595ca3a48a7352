// Playing animations into a scene: channels into local transforms and morph weights, then the
// deformed meshes' bounds and positions (docs/animation.md).
#include <cullkit/scene/animation.hpp>
#include <cullkit/scene/scene.hpp>

#include <algorithm>
#include <array>
#include <cmath>

namespace cullkit {

namespace {

bool finite(const Aabb& b) noexcept {
  for (int c = 0; c < 3; ++c) {
    if (!std::isfinite(b.min[c]) || !std::isfinite(b.max[c])) return false;
  }
  return true;
}

void play_channel(Scene& scene, const Animation& a, const AnimationChannel& ch, double t) {
  const AnimationSampler& s = a.samplers[ch.sampler];
  SceneGraph& g = scene.graph;
  if (ch.path == AnimationPath::weights) {
    if (ch.deformed >= scene.animation.deformed.size()) return;
    std::vector<float>& w = scene.animation.deformed[ch.deformed].weights;
    if (w.size() >= s.components) sample(s, t, false, w);
    return;
  }
  if (ch.node >= g.size()) return;
  std::array<float, 4> v{};
  sample(s, t, ch.path == AnimationPath::rotation, v);
  LocalTransform l = g.local(ch.node);
  switch (ch.path) {
    case AnimationPath::translation: {
      const glm::vec3 tr(v[0], v[1], v[2]);
      if (tr == l.translation) return;
      l.translation = tr;
      break;
    }
    case AnimationPath::rotation: {
      const glm::quat q(v[3], v[0], v[1], v[2]);  // glTF stores x, y, z, w
      if (q == l.rotation) return;
      l.rotation = q;
      break;
    }
    case AnimationPath::scale: {
      const glm::vec3 sc(v[0], v[1], v[2]);
      if (sc == l.scale) return;
      l.scale = sc;
      break;
    }
    case AnimationPath::weights:
      return;
  }
  g.set_local(ch.node, l);  // marks only this node (and so its subtree) for update()
}

}  // namespace

BoundingVolumes box_volumes(const Aabb& box) noexcept {
  BoundingVolumes v;
  if (box.empty()) return v;
  v.aabb = box;
  v.obb = obb_from_aabb(box);
  v.sphere.center = box.center();
  const float r = 0.5f * glm::length(box.max - box.min);
  // Rounding of the centre and the length: a relative pad (as the scene graph's merges use).
  v.sphere.radius = r * (1.0f + 4e-6f) + 4e-6f * glm::length(v.sphere.center);
  return v;
}

float SceneAnimation::start_time() const noexcept {
  if (animations.empty()) return 0.0f;
  float t = animations.front().start;
  for (const Animation& a : animations) t = std::min(t, a.start);
  return t;
}

float SceneAnimation::end_time() const noexcept {
  float t = 0.0f;
  for (const Animation& a : animations) t = std::max(t, a.end);
  return t;
}

void play(Scene& scene, double t, int clip) {
  const std::vector<Animation>& all = scene.animation.animations;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (clip >= 0 && static_cast<std::size_t>(clip) != i) continue;
    for (const AnimationChannel& ch : all[i].channels) play_channel(scene, all[i], ch, t);
  }
}

AnimateStatus refresh_deformed(Scene& scene, bool positions) {
  AnimateStatus status = AnimateStatus::ok;
  const SceneAnimation& anim = scene.animation;
  for (const DeformedMesh& d : anim.deformed) {
    if (d.mesh < 0 || static_cast<std::size_t>(d.mesh) >= scene.meshes.size()) continue;
    if (d.skin >= 0) {
      Aabb box = skin_bounds(anim, d, scene.graph);
      if (!finite(box)) {
        status = AnimateStatus::not_finite;
        box = Aabb{};
      }
      scene.graph.set_mesh_bounds(d.mesh, box_volumes(box));
    }
    if (!positions) continue;
    Mesh& mesh = scene.meshes[static_cast<std::size_t>(d.mesh)];
    for (std::size_t p = 0; p < mesh.primitives.size() && p < d.primitives.size(); ++p) {
      Primitive& prim = mesh.primitives[p];
      deform_positions(anim, d, scene.graph, p, prim.positions);
      for (const glm::vec3& x : prim.positions) {
        if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z)) {
          status = AnimateStatus::not_finite;
          break;
        }
      }
      if (!prim.normals.empty()) compute_vertex_normals(prim);
    }
  }
  return status;
}

AnimateStatus animate(Scene& scene, double t, bool positions, int clip) {
  play(scene, t, clip);
  scene.graph.update();
  const AnimateStatus status = refresh_deformed(scene, positions);
  scene.graph.update();
  return status;
}

}  // namespace cullkit
