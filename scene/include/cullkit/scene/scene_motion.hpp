#pragma once
// Seeded motion for generated scenes ("gen:city:n=100000,seed=1,moving=0.1"): a fraction of the
// mesh nodes moves every frame along its own closed path, so tests and benchmarks can drive a
// Culler's per-frame update with a reproducible moving scene. Paths: each moving node circles
// its starting point in the ground plane (radius 1-4x its own footprint, 4-12 m/s) while
// spinning about the vertical axis (0.2-1 rad/s), starting at its generated transform at t = 0.
#include <cullkit/scene/scene.hpp>

#include <cstdint>
#include <string_view>
#include <vector>

namespace cullkit {

/// How much of a scene moves.
struct MotionParams {
  double fraction{0.0};   ///< Share of the mesh nodes that move, in [0, 1].
  std::uint64_t seed{1};  ///< PRNG seed of the selection and the paths.
};

/// Moving nodes of a scene and their paths.
struct SceneMotion {
  std::vector<NodeId> nodes;         ///< Moving nodes (mesh nodes without children), ascending.
  std::vector<LocalTransform> base;  ///< Their local transforms at t = 0.
  std::vector<glm::vec4> path;       ///< Per node: radius (m), angular speed (rad/s), phase, spin (rad/s).

  /// Local transform of moving node i at time t (seconds).
  [[nodiscard]] LocalTransform local_at(std::size_t i, double t) const noexcept;
  /// Sets every moving node's local transform at time t (then call SceneGraph::update()).
  void apply(SceneGraph& graph, double t) const;
};

/// The motion keys of a generator spec: moving=F (fraction, default 0) and moving_seed=S (default
/// the spec's seed, or 1). Throws LoadError naming the key on a bad value; other keys are ignored
/// (generate_scene() checks them).
[[nodiscard]] MotionParams motion_params(std::string_view spec);
/// Picks round(fraction * mesh nodes without children) of them with a seeded PRNG and gives each
/// a path (deterministic: the same scene and params give the same motion everywhere).
[[nodiscard]] SceneMotion generate_motion(const Scene& scene, const MotionParams& params);

}  // namespace cullkit
