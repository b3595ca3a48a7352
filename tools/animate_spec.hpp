#pragma once
// `--animate START:END:STEPS` (validate, bench) and `--time T` (render): glTF animation time in
// seconds, played into the scene before culling (docs/animation.md).
#include <cullkit/scene/scene.hpp>

#include <cstdint>
#include <string>

namespace cullkit::cli {

/// Frames at evenly spaced times from start to end (both included; one step plays `start`).
struct AnimateSpec {
  double start{0.0};       ///< Seconds.
  double end{0.0};         ///< Seconds, >= start.
  std::uint32_t steps{1};  ///< Frames, >= 1.

  /// Time of frame k in [0, steps).
  [[nodiscard]] double time(std::uint32_t k) const noexcept {
    return steps <= 1 ? start
                      : start + (end - start) * static_cast<double>(k) / static_cast<double>(steps - 1);
  }
};

/// Parses "START:END:STEPS" (finite seconds, START <= END, STEPS in [1, 100000]); throws
/// CLI::ValidationError naming `option`.
[[nodiscard]] AnimateSpec parse_animate_spec(const std::string& text,
                                             const std::string& option = "--animate");
/// Plays every animation of the scene at time t (animate(): transforms, skin bounds, deformed
/// positions); throws std::runtime_error when the pose is not finite.
void play_scene_at(Scene& scene, double t);

}  // namespace cullkit::cli
