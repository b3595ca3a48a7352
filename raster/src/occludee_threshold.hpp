#pragma once
// Internal: the occludee test's depth threshold, shared by the occlusion buffers
// (OcclusionBuffer, MaskedOcclusionBuffer), whose contracts state the same margin.

namespace cullkit::detail {

/// Relative margin of the occludee test: hidden only when the occluder is nearer by this much.
inline constexpr double occludee_margin = 1e-5;

/// Inverse-depth threshold of an occludee test at depth `nearest` (> 0): a pixel hides the
/// occludee when its stored inverse depth exceeds it.
[[nodiscard]] inline float occludee_threshold(float nearest) noexcept {
  return static_cast<float>(1.0 / static_cast<double>(nearest) * (1.0 + occludee_margin));
}

}  // namespace cullkit::detail
