#pragma once
// Internal: SplitMix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number generators",
// 2014), the oracle's seeded generator: small, and the same numbers on every platform (no
// std::distribution).
#include <cstddef>
#include <cstdint>

namespace cullkit::detail {

/// SplitMix64 state and the draws the oracle uses.
struct SplitMix64 {
  std::uint64_t state;
  /// Next 64 random bits.
  std::uint64_t next() noexcept {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1) from the top 24 bits (exact in float).
  float uniform() noexcept { return static_cast<float>(next() >> 40) * (1.0f / 16777216.0f); }
  /// Uniform integer in [0, n) (0 when n is 0).
  std::size_t below(std::size_t n) noexcept { return n == 0 ? 0 : static_cast<std::size_t>(next() % n); }
};

}  // namespace cullkit::detail
