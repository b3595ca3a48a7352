#pragma once
// Internal: the data the shaded renderer's tile kernels share (renderer.cpp, the scalar reference,
// and shaded_kernel_avx2.cpp).
//
// A frame is rasterised per 64 x 64 tile into tile-local sample buffers (depth and RGBA8 per
// sample, pixel-major: sample s of tile pixel (x, y) at (y * 64 + x) * S + s). Opaque triangles
// of the 4-sample SIMD path run in two steps: the coverage kernel tests the 4 samples of a pixel
// at once (exact 64-bit edge functions, the same double-precision depth as the scalar reference,
// so coverage and depth are bit-identical) and writes depth; each pixel with a passing sample
// becomes a ShadeRequest, and requests are shaded 8 at a time (one lane per pixel) in submission
// order, so the colour of a sample is still that of the last triangle that won its depth test.
#include <cullkit/raster/raster_types.hpp>

#include <array>
#include <cstdint>

namespace cullkit::detail {

/// Attributes a screen triangle carries per vertex (divided by w): world position and normal for
/// Phong shading, else the vertex colour in the first three.
inline constexpr int shaded_attrs = 6;

/// One screen triangle of the shaded renderer (pixel y runs down, positive orientation).
struct ShadedTri {
  std::int64_t a[3], b[3], c[3];  ///< E'_i(P) = a X + b Y + c (top-left bias included), P in 1/256 px.
  std::int64_t bias[3];           ///< 1 where the top-left rule subtracted one, else 0.
  double inv_area2;               ///< 1 / (doubled area in 1/256 px squared).
  float z[3];                     ///< NDC depth per vertex.
  float inv_w[3];                 ///< 1 / w per vertex.
  std::array<float, shaded_attrs> attr_w[3];  ///< Attributes divided by w.
  int x0, y0, x1, y1;                         ///< Pixel box, clamped to the image (inclusive).
  std::uint32_t draw;                         ///< Index of the draw record.
};

/// Tile-local sample buffers of one tile (pixel (x, y) of the image is local (x - x0, y - y0)).
struct TileView {
  float* depth;         ///< tile_size * tile_size * S floats.
  std::uint8_t* color;  ///< 4 bytes per sample.
  int x0, y0, x1, y1;   ///< Image pixels of the tile, [x0, x1) x [y0, y1).
};

/// A pixel an opaque triangle won at least one sample of: shade it at barycentrics (l0, l1) of
/// the first winning sample and write the colour to the samples in `mask`.
struct ShadeRequest {
  double l0, l1;         ///< Barycentric weights of vertices 0 and 1.
  const ShadedTri* tri;  ///< The triangle.
  std::uint32_t sample;  ///< Index of the pixel's first sample in the tile buffers.
  std::uint32_t mask;    ///< Samples to colour (bit s = sample s).
};

/// 4-sample coverage and depth of one opaque triangle in one tile with AVX2 (exact, bit-identical
/// to the scalar reference); writes depth when `depth_write`, appends one request per pixel to
/// `out` (room for tile_size^2) and returns the count. offs: sample offsets in 1/256 px.
int cover4_avx2(const ShadedTri& t, const TileView& tile, DepthCompare compare, bool depth_write,
                const std::array<std::array<int, 2>, 4>& offs, ShadeRequest* out) noexcept;

/// Per-frame lighting for the SIMD shader (world space, see renderer.hpp for the model).
struct PhongFrame {
  float eye[3];                                     ///< Eye position.
  float forward[3];                                 ///< View direction (unit).
  float ambient[3];                                 ///< C_A.
  int light_count;                                  ///< Lights in use (<= 8).
  int kind[8];                                      ///< 0 point, 1 directional, 2 spot.
  float pos[8][3];                                  ///< Position (point, spot).
  float dir[8][3];                                  ///< Unit direction the light travels.
  float color[8][3];                                ///< C_l.
  float att[8][3];                                  ///< c0, c1, c2.
  float spot_exp[8], spot_cos[8];                   ///< Spot exponent and cut-off cosine.
  bool blinn;                                       ///< Half vector (true) or reflection vector.
  bool cue;                                         ///< Depth cueing on.
  float cue_color[3], cue_near, cue_far, cue_bmin;  ///< Depth cue parameters.
};

/// Material of one lane (k_a, k_d, k_s, shininess).
struct PhongMaterial {
  float ka[3], kd[3], ks[3], shininess;  ///< Reflectances and exponent.
};

/// Shades `n` <= 8 Phong requests with AVX2 (one lane each; `mats[i]` is request i's material) and
/// writes RGBA8 (alpha 255) to their masked samples of `color`.
void shade8_avx2(const PhongFrame& frame, const ShadeRequest* req, const PhongMaterial* const* mats, int n,
                 std::uint8_t* color) noexcept;

}  // namespace cullkit::detail
