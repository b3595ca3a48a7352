#pragma once
// Deterministic random numbers for the scene generators: splitmix64 plus integer/float helpers
// built only from integer arithmetic and IEEE-exact float operations, so a seed gives bit-identical
// scenes on every platform (std::*_distribution is implementation-defined).
#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include <cmath>
#include <cstdint>

namespace cullkit::detail {

/// splitmix64 (Steele, Lea, Flood 2014): passes BigCrush, one 64-bit state word.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) noexcept : state_(seed) {}
  /// Next 64 random bits.
  std::uint64_t next() noexcept {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  /// Uniform float in [0, 1) with 24 random bits.
  float uniform() noexcept { return static_cast<float>(next() >> 40) * 0x1.0p-24f; }
  /// Uniform float in [lo, hi).
  float uniform(float lo, float hi) noexcept { return lo + (hi - lo) * uniform(); }
  /// Integer in [0, n) (multiply-shift; bias below 2^-32, irrelevant here).
  std::uint32_t below(std::uint32_t n) noexcept {
    return static_cast<std::uint32_t>(((next() >> 32) * static_cast<std::uint64_t>(n)) >> 32);
  }
  /// Approximately standard normal (Irwin-Hall sum of four uniforms, rescaled): no libm call.
  float normal() noexcept {
    const float s = uniform() + uniform() + uniform() + uniform() - 2.0f;
    return s * 1.7320508f;  // variance of the sum is 4/12
  }
  /// Uniformly distributed rotation: rejection sampling in the unit 4-ball, then normalisation
  /// (only sqrt, which IEEE rounds exactly).
  glm::quat rotation() noexcept {
    for (;;) {
      const glm::vec4 q(uniform(-1.0f, 1.0f), uniform(-1.0f, 1.0f), uniform(-1.0f, 1.0f),
                        uniform(-1.0f, 1.0f));
      const float len2 = glm::dot(q, q);
      if (len2 > 1.0f || len2 < 1e-4f) continue;
      const float inv = 1.0f / std::sqrt(len2);
      return glm::quat(q.w * inv, q.x * inv, q.y * inv, q.z * inv);
    }
  }

 private:
  std::uint64_t state_;
};

/// Rotation about +y by k quarter turns (exact constants, no trigonometry).
inline glm::quat quarter_turn_y(std::uint32_t k) noexcept {
  constexpr float h = 0.70710678f;
  switch (k % 4) {
    case 0:
      return {1.0f, 0.0f, 0.0f, 0.0f};
    case 1:
      return {h, 0.0f, h, 0.0f};
    case 2:
      return {0.0f, 0.0f, 1.0f, 0.0f};
    default:
      return {h, 0.0f, -h, 0.0f};
  }
}

}  // namespace cullkit::detail
