#pragma once
// How a projection maps view depth to NDC z. The camera model (raster), view frusta (culling) and
// the oracle all take it, so it lives here, below every module.
//  - standard: NDC z in [-1, 1], near -> -1, far -> +1; clip volume -w <= z <= w. Depth buffers
//    store NDC z, nearer is smaller (compare `less`), clear to 1.
//  - reversed: reversed-Z for precision in large scenes; NDC z in [0, 1], near -> 1, far -> 0
//    (infinite far allowed: z_ndc = n / -z_view); clip volume 0 <= z <= w. Nearer is larger
//    (compare `greater`), clear to 0. Float precision is then nearly uniform in log(distance).

namespace cullkit {

/// How projection matrices map view depth to NDC z (see the file comment).
enum class DepthConvention {
  standard,  ///< NDC z in [-1, 1], near -> -1 (OpenGL).
  reversed,  ///< NDC z in [0, 1], near -> 1, far -> 0 (reversed-Z).
};

/// Smallest NDC z inside the clip volume: -1 (standard) or 0 (reversed).
[[nodiscard]] constexpr float ndc_z_min(DepthConvention c) noexcept {
  return c == DepthConvention::standard ? -1.0f : 0.0f;
}
/// Depth-buffer clear value meaning "nothing drawn" (the far end): 1 (standard) or 0 (reversed).
[[nodiscard]] constexpr float far_depth(DepthConvention c) noexcept {
  return c == DepthConvention::standard ? 1.0f : 0.0f;
}

}  // namespace cullkit
