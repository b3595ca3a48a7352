#pragma once
// Internal: the span fill of OcclusionBuffer::draw_clip (perspective). Eight clip-space
// triangles at a time are set up in float, then each is drawn as one span of whole pixel
// squares per pixel row, eight rows at a time, into the tile-major inverse-depth buffer.
//
// Conservative by construction (the buffer's contract, occlusion_buffer.hpp):
//  * Screen vertices are computed in float; each lies within d of the exact projection
//    (d = 2^-20 (|x/w| + 1) W / 2 per axis, the prefilter's bound). A pixel square widened by d on
//    every side that lies inside the float triangle puts the square itself inside the exact one
//    (the barycentric map between the two moves no point by more than d).
//  * Each edge's coefficients come from float differences of the vertices; the constant is taken
//    at the widened square's worst corner and lowered by a bound of every rounding of the setup
//    and of the row evaluation (magnitudes times 2^-20, i.e. 16 unit roundoffs where at most 9
//    occur). A row's span bound solves the edge for x in float and is moved outward by
//    2^-21 (W + 2) before ceil / floor, so every square inside the span passes the edge.
//  * Depth: the plane of 1/w through the float vertices, with its error at the vertices measured
//    (an affine function's error over a triangle peaks at a vertex), lowered by the evaluation
//    bound and the slope times d, and never below the farthest vertex's 1/w: a lower bound of
//    the exact inverse depth over each covered square.
// Triangles this path does not take (a vertex before the near plane or non-finite, or beyond a
// guard band of 2^14 pixels) are left to the double-precision reference (draw_triangle). The
// kernel body (occlusion_span_fill_kernel.hpp) is compiled once per instruction set over a lane
// type with IEEE float operations only (no FMA, raster builds with -ffp-contract=off), so every
// build writes the same bits.
#include "occlusion_tile_clear.hpp"

#include <glm/glm.hpp>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>

namespace cullkit::detail {

/// Triangles per span-fill batch (and rows per span block).
inline constexpr int occlusion_span_fill_lanes = 8;

/// The buffer a span fill draws into, and the frame's constants.
struct OcclusionSpanFillTarget {
  float* inverse_depth{nullptr};      ///< Tile-major 8 x 8 tiles of inverse depth (max-combined).
  float* tile_min{nullptr};           ///< Per tile: the minimum of its 64 inverse depths.
  std::uint8_t* tile_dirty{nullptr};  ///< Per tile: written this frame (else clean: empty, unwritten).
  int width{0};                       ///< Buffer width in pixels.
  int height{0};                      ///< Buffer height in pixels.
  int tiles_x{0};                     ///< Tiles per row.
  float near_w{0.0f};                 ///< A float >= the reference's tightened near plane.
};

/// What one batch did.
struct OcclusionSpanFillResult {
  std::uint32_t reference{0};      ///< Bit l: triangle l is left to the reference (draw_triangle).
  std::uint32_t drawn{0};          ///< Triangles this path handled (drawn or rejected).
  std::uint32_t rejected{0};       ///< Of those, the ones that cover no pixel square.
  std::uint64_t tiles_touched{0};  ///< 8 x 8 tiles written.
};

/// Calls batch(v, count) for each run of up to eight triangles of `clip` (3 vertices each, a
/// multiple of 3), in order; the last run is copied and padded with zero vertices (the kernels
/// read eight triangles; lanes past `count` are idle).
template <class F>
void for_each_span_batch(std::span<const glm::vec4> clip, F&& batch) {
  constexpr int lanes = occlusion_span_fill_lanes;
  for (std::size_t t = 0; t < clip.size(); t += 3 * lanes) {
    const std::size_t count = std::min<std::size_t>(lanes, (clip.size() - t) / 3);
    const glm::vec4* v = clip.data() + t;
    glm::vec4 padded[3 * lanes];
    if (count < lanes) {
      std::fill(std::copy(v, v + 3 * count, padded), padded + 3 * lanes, glm::vec4(0.0f));
      v = padded;
    }
    batch(v, static_cast<int>(count));
  }
}

/// Draws triangles 0..count-1 (count <= 8) of `v` (3 clip vertices each, perspective) into
/// `target`; the scalar reference build.
[[nodiscard]] OcclusionSpanFillResult occlusion_span_fill_scalar(
    const glm::vec4* v, int count, const OcclusionSpanFillTarget& target) noexcept;
/// The same with SSE4.1 (only call when cpu_has_sse41()); identical results.
[[nodiscard]] OcclusionSpanFillResult occlusion_span_fill_sse41(
    const glm::vec4* v, int count, const OcclusionSpanFillTarget& target) noexcept;
/// The same with AVX2 (only call when cpu_has_avx2()); identical results.
[[nodiscard]] OcclusionSpanFillResult occlusion_span_fill_avx2(
    const glm::vec4* v, int count, const OcclusionSpanFillTarget& target) noexcept;

}  // namespace cullkit::detail
