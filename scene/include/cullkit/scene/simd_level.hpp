#pragma once
// Which SIMD kernels a component uses. One enum for every module: the depth-only rasterizer and
// the occlusion buffer (raster) and the frustum batches (culling) take it, so a culler
// configuration passes one value to all of them. Choosing a level never changes results: every
// kernel family gives bit-identical output at every level.
#include <cstdint>

namespace cullkit {

/// Kernel choice. Levels the CPU lacks (cpu_features.hpp) fall back to the next narrower one.
enum class SimdLevel : std::uint8_t {
  best,    ///< The widest the CPU supports: AVX-512, AVX2, then the 4-lane kernels.
  scalar,  ///< Portable reference loops.
  sse41,   ///< 4 lanes: SSE4.1 where a kernel needs it (raster; scalar without it), SSE2 otherwise.
  avx2,    ///< 8 lanes (falls back to the 4-lane kernels, then scalar, when unsupported).
  /// 16 lanes (AVX-512F) where a kernel has them (the occlusion buffer); the AVX2 kernels
  /// elsewhere. Falls back to avx2 when unsupported.
  avx512,
};

/// Lower-case name of a level ("best", "scalar", "sse41", "avx2", "avx512"), for reports.
[[nodiscard]] constexpr const char* to_string(SimdLevel level) noexcept {
  switch (level) {
    case SimdLevel::best:
      return "best";
    case SimdLevel::scalar:
      return "scalar";
    case SimdLevel::sse41:
      return "sse41";
    case SimdLevel::avx2:
      return "avx2";
    case SimdLevel::avx512:
      return "avx512";
  }
  return "?";
}

}  // namespace cullkit
