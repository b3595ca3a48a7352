// The per-frame scene motion of --animate and its hand-over to the Culler (scene_player.hpp).
#include "scene_player.hpp"

#include "animate_spec.hpp"

#include <stdexcept>

namespace cullkit::cli {

ScenePlayer::ScenePlayer(const Scene& scene, const std::string& source)
    : deforms_(!scene.animation.deformed.empty()) {
  if (source.rfind("gen:", 0) == 0) {
    const MotionParams params = motion_params(source);
    if (params.fraction > 0.0) motion_ = generate_motion(scene, params);
  }
}

void ScenePlayer::play(Scene& scene, double t) const {
  if (!motion_.nodes.empty()) {
    motion_.apply(scene.graph, t);
    scene.graph.update();
    return;
  }
  play_scene_at(scene, t);
}

UpdateStats follow_scene(const Scene& scene, Culler& culler) {
  for (std::uint32_t o = 0; o < culler.object_count(); ++o) {
    if (!culler.is_live(o)) continue;
    const NodeId n = culler.object_node(o);
    if (n == invalid_node) continue;
    const glm::mat4& w = scene.graph.world(n);
    if (w == culler.object_world(o)) continue;
    if (const ObjectStatus s = culler.set_world(o, w); s != ObjectStatus::ok) {
      throw std::runtime_error("cannot move object " + std::to_string(o) + " (node " + std::to_string(n) +
                               "): " + to_string(s));
    }
  }
  return culler.update();
}

}  // namespace cullkit::cli
