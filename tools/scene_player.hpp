#pragma once
// Per-frame motion for `validate` and `bench` with --animate: poses the scene (its glTF
// animations, or a generated scene's seeded motion, gen:...,moving=F) and hands the new world
// matrices to a Culler through the engine object API (set_world() + update()), as an engine
// would. Scenes whose meshes deform (skins, morph targets) change mesh bounds and positions, which
// the object API does not take: for them the caller rebuilds the Culler per frame instead.
#include <cullkit/culling/culler.hpp>
#include <cullkit/scene/scene.hpp>
#include <cullkit/scene/scene_motion.hpp>

#include <string>

namespace cullkit::cli {

/// Poses a scene at animation times.
class ScenePlayer {
 public:
  /// `source` is the scene's path or gen: spec; a gen: spec with moving=F > 0 plays that motion
  /// (throws LoadError naming a bad moving= value), anything else its glTF animations.
  ScenePlayer(const Scene& scene, const std::string& source);
  /// Poses `scene` (the one given at construction, or a copy of it) at time t seconds: the
  /// generated motion (then SceneGraph::update()), or every glTF animation (play_scene_at()).
  void play(Scene& scene, double t) const;
  /// True when posing changes mesh shapes (skinned or morphed meshes): a Culler must be rebuilt
  /// per frame, the object API only moves objects.
  [[nodiscard]] bool deforms() const noexcept { return deforms_; }
  /// Objects of the generated motion (0 for glTF animation).
  [[nodiscard]] std::size_t generated_movers() const noexcept { return motion_.nodes.size(); }

 private:
  SceneMotion motion_;
  bool deforms_{false};
};

/// Hands every object's world matrix in the posed scene graph that differs from the Culler's to
/// set_world(), then update(). Throws std::runtime_error naming the node when a matrix is refused.
UpdateStats follow_scene(const Scene& scene, Culler& culler);

}  // namespace cullkit::cli
