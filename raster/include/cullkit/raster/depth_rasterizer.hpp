#pragma once
// Depth-only fast path for occlusion culling: clip-space triangles in, a float depth buffer out.
// No attributes. Pipeline: homogeneous clipping (near/far always, sides only beyond the guard
// band), fixed-point setup (subpixel_bits), backface culling by signed area, binning into 64 x 64
// tiles, then tiles in parallel (TBB), each walking 8 x 8 blocks: per block every edge is
// classified exactly in 64-bit integers (outside / inside / partial) and partial edges are
// evaluated per pixel in 32-bit lanes (SSE4.1 or AVX2; scalar reference). Depth is the plane
// z_ndc(x, y) through the three vertices evaluated at pixel centres in float, in a fixed order of
// operations, clamped to the triangle's depth range: every kernel gives the same bits.
// Coverage follows the top-left rule (a pixel centre on an edge belongs to the triangle only on a
// top or left edge), so a shared edge is drawn exactly once. Triangles are processed in
// submission order inside each tile: the result never depends on the thread count.
#include <cullkit/raster/camera.hpp>
#include <cullkit/raster/framebuffer.hpp>
#include <cullkit/raster/raster_types.hpp>

#include <glm/glm.hpp>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

namespace cullkit {

/// Options of a depth-only frame.
struct DepthRasterOptions {
  CullMode cull{CullMode::none};                     ///< Face culling.
  DepthCompare compare{DepthCompare::less};          ///< Depth test (writes when it passes).
  DepthConvention depth{DepthConvention::standard};  ///< Clip-space z range (near/far planes).
  bool y_down{true};                                 ///< Viewport y direction (camera.hpp).
  SimdLevel simd{SimdLevel::best};                   ///< Kernel.
  int threads{0};  ///< 0 = TBB's default concurrency, 1 = calling thread only, n = at most n.
};

/// Counters of the last frame.
struct DepthRasterStats {
  std::uint64_t triangles{0};  ///< Triangles submitted.
  std::uint64_t culled{0};     ///< Rejected: outside the view volume, backfacing or zero area.
  std::uint64_t clipped{0};    ///< Triangles that needed polygon clipping.
  std::uint64_t drawn{0};      ///< Screen triangles set up and binned (after clipping).
};

/// Kernel that the given request resolves to on this CPU (never `best`).
[[nodiscard]] SimdLevel resolve_simd_level(SimdLevel requested) noexcept;

/// Kernel the DepthRasterizer runs for a request on this CPU: resolve_simd_level(), with avx512
/// mapped to avx2 (it has no 16-lane kernel).
[[nodiscard]] SimdLevel depth_raster_simd_level(SimdLevel requested) noexcept;

/// Reusable depth-only rasterizer. Keeps its scratch (setup triangles, bins) between frames:
/// after the first frames of a given size nothing is allocated. Not thread-safe itself (use one
/// per thread); it parallelises internally.
class DepthRasterizer {
 public:
  /// Creates an empty rasterizer.
  DepthRasterizer();
  ~DepthRasterizer();
  DepthRasterizer(DepthRasterizer&&) noexcept;
  DepthRasterizer& operator=(DepthRasterizer&&) noexcept;

  /// Starts a frame into caller-owned `depth` (width * height floats, row 0 on top; NOT cleared).
  /// size_mismatch / bad_argument on bad sizes (1..max_image_side).
  [[nodiscard]] RasterStatus begin(std::span<float> depth, int width, int height,
                                   const DepthRasterOptions& options);
  /// Adds triangles: 3 consecutive clip-space vertices each (clip.size() % 3 == 0).
  /// non_finite_input when a vertex has NaN/Inf (nothing of this call is added).
  [[nodiscard]] RasterStatus add(std::span<const glm::vec4> clip);
  /// Adds indexed triangles (3 indices each, every index < clip.size()).
  [[nodiscard]] RasterStatus add(std::span<const glm::vec4> clip, std::span<const std::uint32_t> indices);
  /// Rasterises everything added since begin() into the depth buffer.
  [[nodiscard]] RasterStatus end();

  /// One-shot frame: begin(), add(clip), end().
  [[nodiscard]] RasterStatus render(std::span<const glm::vec4> clip, std::span<float> depth, int width,
                                    int height, const DepthRasterOptions& options);
  /// Same setup and coverage as render(), but increments counts[pixel] for every covered pixel
  /// (no depth test): a test hook for watertightness (each pixel of a closed tiling counted once).
  [[nodiscard]] RasterStatus count_coverage(std::span<const glm::vec4> clip, std::span<std::uint32_t> counts,
                                            int width, int height, const DepthRasterOptions& options);

  /// Counters of the last frame.
  [[nodiscard]] const DepthRasterStats& stats() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Transforms points by a 4x4 matrix into clip space: out[i] = m * vec4(p[i], 1).
/// out.size() must equal points.size() (size_mismatch otherwise).
[[nodiscard]] RasterStatus transform_to_clip(std::span<const glm::vec3> points, const glm::mat4& m,
                                             std::span<glm::vec4> out) noexcept;

}  // namespace cullkit
