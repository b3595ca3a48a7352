#pragma once
// Small enums shared by the depth-only and the shaded rasterizer (SimdLevel, the kernel choice,
// comes from scene/ because culling takes it too).
#include <cullkit/scene/simd_level.hpp>

#include <cstdint>

namespace cullkit {

/// Depth test: a fragment passes when `compare(fragment_depth, stored_depth)` holds.
enum class DepthCompare : std::uint8_t {
  less,           ///< fragment < stored (standard depth).
  less_equal,     ///< fragment <= stored.
  greater,        ///< fragment > stored (reversed-Z).
  greater_equal,  ///< fragment >= stored.
  equal,          ///< fragment == stored.
  not_equal,      ///< fragment != stored.
  always,         ///< Always passes.
  never,          ///< Never passes.
};

/// Which faces are discarded. Front = counter-clockwise in NDC (x right, y up), as in glTF.
enum class CullMode : std::uint8_t {
  none,   ///< Draw both faces.
  back,   ///< Discard clockwise (back) faces.
  front,  ///< Discard counter-clockwise (front) faces.
};

/// Number of sub-pixel bits of the fixed-point vertex positions (1/256 pixel).
inline constexpr int subpixel_bits = 8;
/// Guard band: screen positions within [-guard_band_pixels, guard_band_pixels] are rasterised
/// directly; triangles reaching beyond are clipped against it in homogeneous space first, so all
/// fixed-point edge-function products fit in 64 bits and in-block values in 32 bits.
inline constexpr int guard_band_pixels = 32768;

/// Evaluates a depth compare.
[[nodiscard]] constexpr bool depth_passes(DepthCompare c, float fragment, float stored) noexcept {
  switch (c) {
    case DepthCompare::less:
      return fragment < stored;
    case DepthCompare::less_equal:
      return fragment <= stored;
    case DepthCompare::greater:
      return fragment > stored;
    case DepthCompare::greater_equal:
      return fragment >= stored;
    case DepthCompare::equal:
      return fragment == stored;
    case DepthCompare::not_equal:
      return fragment != stored;
    case DepthCompare::always:
      return true;
    case DepthCompare::never:
      return false;
  }
  return false;
}

}  // namespace cullkit
