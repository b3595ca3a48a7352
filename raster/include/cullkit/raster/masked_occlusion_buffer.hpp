#pragma once
// Coverage-mask occlusion buffer: the depth representation of Andersson, Hasselgren and
// Akenine-Moeller, "Masked Software Occlusion Culling" (HPG 2016), drawn by cullkit's conservative
// span fill. Per 32 x 8 tile it keeps a 256-bit coverage mask and two depths instead of a depth
// per pixel: one 64-byte line per 256 pixels (a 1920 x 1080 buffer is 520 KB instead of 8 MB), so
// drawing large occluders costs per tile, not per pixel. OcclusionBuffer keeps a depth per pixel:
// tighter (every pixel its own plane bound) and with the culler's occluder forms (indexed meshes
// with adjacency, convex solids, union coverage); this buffer is for clip-space triangle streams.
//
// Contract (perspective projections; clip w = view depth), the same as OcclusionBuffer's:
// * Each pixel holds an upper bound D of the view depth at which occluder geometry covers the
//   whole pixel square [i, i+1) x [j, j+1) of x_s = (x_ndc + 1) W / 2, y_s = (1 - y_ndc) H / 2.
//   Empty pixels hold +infinity.
// * A triangle covers the pixel squares its float span fill proves inside it (the per-pixel
//   buffer's, the same squares; its double-precision reference for triangles reaching in front
//   of the near plane, beyond the guard band or too large for float); per tile, its depth bound
//   is the farthest of its plane over the covered squares. Tiles merge layers so that each pixel's
//   bound only ever moves nearer while staying an upper bound (docs/raster.md).
// * Tests: a rectangle is hidden when every pixel in it holds a depth < nearest_w / (1 + 1e-5);
//   a box reaching in front of the near plane is never hidden.
// Kernels: scalar reference, SSE4.1 and AVX2 (chosen at run time), identical bits.
#include <cullkit/raster/occlusion_buffer.hpp>
#include <cullkit/raster/raster_types.hpp>
#include <cullkit/scene/aabb.hpp>

#include <glm/glm.hpp>

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace cullkit {

/// Counters of the draws since begin().
struct MaskedDrawStats {
  std::uint64_t triangles{0};      ///< Triangles submitted.
  std::uint64_t reference{0};      ///< Of those, drawn by the double-precision reference.
  std::uint64_t rejected{0};       ///< Covering no pixel square, or non-finite.
  std::uint64_t tiles_touched{0};  ///< 32 x 8 tiles changed.
};

/// Conservative coverage-mask occlusion buffer (see the file comment). Allocates only in
/// resize(). Not thread-safe for draws; const queries may run from many threads.
class MaskedOcclusionBuffer {
 public:
  static constexpr int tile_width = 32;  ///< Tile width in pixels (one 32-bit mask row).
  static constexpr int tile_height = 8;  ///< Tile height in pixels.
  /// An empty 0 x 0 buffer.
  MaskedOcclusionBuffer() = default;
  /// Sizes the buffer (allocates) and clears it; bad_argument outside 1..4096 per side.
  [[nodiscard]] RasterStatus resize(int width, int height, SimdLevel simd = SimdLevel::best);
  /// Starts a frame: every pixel empty, counters reset, near plane at clip w = near (> 0, finite;
  /// else bad_argument).
  [[nodiscard]] RasterStatus begin(float near);
  /// Width in pixels.
  [[nodiscard]] int width() const noexcept { return width_; }
  /// Height in pixels.
  [[nodiscard]] int height() const noexcept { return height_; }
  /// Kernel in use (never `best`).
  [[nodiscard]] SimdLevel simd() const noexcept { return simd_; }
  /// Draws perspective clip-space triangles (3 consecutive vertices each, either winding) where
  /// they lie beyond the near plane. Non-finite triangles are skipped (counted as rejected);
  /// bad_index when clip.size() % 3 != 0 (nothing drawn). Allocates nothing.
  [[nodiscard]] RasterStatus draw_clip(std::span<const glm::vec4> clip);
  /// True when some pixel of `rect` (clamped to the buffer) may show a point at depth `nearest`
  /// (clip w): the rectangle is not proven hidden. An empty rectangle is hidden.
  [[nodiscard]] bool rect_visible(const OcclusionRect& rect, float nearest) const noexcept;
  /// False when the box (world space) is proven hidden or off screen; true when it may be visible,
  /// always for a box crossing the near plane (project_box()).
  [[nodiscard]] bool box_visible(const glm::mat4& clip_from_world, const Aabb& box) const noexcept;
  /// Occluder depth bound of pixel (x, y) (clip w): +infinity when empty or outside the buffer.
  [[nodiscard]] float depth_at(int x, int y) const noexcept;
  /// Copies the depth row-major into `out` (width * height floats); false on a size mismatch.
  bool read_depth(std::span<float> out) const noexcept;
  /// Counters since begin().
  [[nodiscard]] const MaskedDrawStats& stats() const noexcept { return stats_; }
  /// Bytes of storage held (capacity).
  [[nodiscard]] std::size_t capacity_bytes() const noexcept;

 private:
  // Lower bound of 1/w of pixel (x, y) inside the buffer.
  [[nodiscard]] float inverse_depth_at(int x, int y) const noexcept;
  // Tile t's 16 words (masked_tile.hpp: 8 mask rows, z0, z1, padding).
  [[nodiscard]] const std::uint32_t* tile_words(std::size_t t) const noexcept;
  int width_{0}, height_{0};
  int tiles_x_{0}, tiles_y_{0};
  SimdLevel simd_{SimdLevel::scalar};
  float near_{1.0f};
  // Per tile (row-major) one 64-byte line: 8 mask rows (bit i = column i of the tile), and the
  // lower bounds of 1/w of every pixel (z0) and of the pixels in the mask (z1), 0 = empty.
  std::vector<std::uint32_t> storage_;
  std::size_t first_tile_{0};  // words before the first (64-byte aligned) tile
  MaskedDrawStats stats_;
};

}  // namespace cullkit
