#pragma once
// Inner-conservative occluder depth for occlusion culling. Each pixel of a small buffer holds the
// FARTHEST view depth (clip w, i.e. distance along the view axis for a perspective projection)
// that an occluder reaches over that pixel, counting an occluder triangle at a pixel only where
// it covers the WHOLE pixel square. Any point projecting into the pixel with a larger view depth
// is therefore hidden by real geometry: the ray through it hits the occluder no farther than the
// stored depth. Empty pixels hold +infinity.
//
// Method: triangles are transformed to clip space; a triangle with a vertex at w < min_w (in
// front of or crossing the near plane) is skipped (fewer occluders is always conservative). A
// pixel is covered when its four corners are inside all three edges with a positive margin
// (edge functions in double); 1/w is affine in screen space, so the farthest depth over the
// square is 1 / min(1/w at the four corners), rounded up by a relative 1e-6. The buffer keeps the
// minimum over triangles (nearest of the occluders' farthest depths). Perspective projections
// only (for orthographic views w is constant and the buffer carries no depth information).
//
// Screen mapping (same as raster/camera.hpp Viewport with y_down): x_s = (x_ndc + 1) W / 2,
// y_s = (1 - y_ndc) H / 2; pixel (i, j) is the square [i, i+1) x [j, j+1).
#include <glm/glm.hpp>

#include <cstdint>
#include <span>

namespace cullkit {

/// Counters of one draw_conservative_depth() call.
struct ConservativeDepthStats {
  std::uint64_t triangles{0};             ///< Triangles submitted.
  std::uint64_t triangles_near{0};        ///< Skipped: a vertex in front of min_w (near plane).
  std::uint64_t triangles_degenerate{0};  ///< Skipped: zero screen area or non-finite.
  std::uint64_t pixels_written{0};        ///< Pixels whose depth decreased.
};

/// Sets every pixel to +infinity (no occluder).
void clear_conservative_depth(std::span<float> depth) noexcept;

/// Draws an indexed triangle list (model-space positions, 3 indices per triangle) with
/// clip = clip_from_model * (p, 1) into the width x height buffer `depth` (row-major, row 0 at
/// the top). Indices out of range or a short buffer are skipped/ignored (no UB). Allocates
/// nothing; not thread-safe on the same buffer.
ConservativeDepthStats draw_conservative_depth(const glm::mat4& clip_from_model,
                                               std::span<const glm::vec3> positions,
                                               std::span<const std::uint32_t> indices, int width, int height,
                                               std::span<float> depth, float min_w) noexcept;

}  // namespace cullkit
