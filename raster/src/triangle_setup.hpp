#pragma once
// Internal: fixed-point triangle setup shared by the depth-only and the shaded rasterizer.
//
// Screen positions are snapped to 1/256 pixel (subpixel_bits = 8): X = round(x_s * 256). For a
// triangle made counter-clockwise in pixel coordinates (positive doubled area), edge i runs from
// vertex i to vertex i+1 and the edge function (Pineda 1988) E_i(P) = A_i X + B_i Y + C_i with A_i = Y_i -
// Y_{i+1}, B_i = X_{i+1} - X_i is > 0 strictly inside. Top-left rule: a sample exactly on an edge belongs to
// the triangle only when the edge is a left edge (A > 0) or a top edge (A == 0, B > 0, i.e. the interior lies
// towards +y in pixel coordinates); E'_i = E_i - (top_left ? 0 : 1) >= 0 is then the exact, half-open
// coverage test. A shared edge has opposite (A, B) in its two triangles, so exactly one owns a sample on it:
// no gaps, no double cover.
//
// The depth-only kernels evaluate S_i(px, py) = floor(E'_i(pixel centre) / 256), which changes by
// exactly A_i per pixel in x and B_i per pixel in y (the pixel step of E' is 256 A_i), and has the
// same sign as E'_i. Inside the guard band |A|, |B| < 2^24, so S fits 32 bits inside an 8 x 8
// block that an edge crosses; per block each edge is classified exactly in 64 bits first.
#include <cullkit/raster/raster_types.hpp>

#include <cstdint>

namespace cullkit::detail {

/// One screen triangle ready for the depth-only kernels.
struct DepthTri {
  std::int32_t a[3];    ///< S step per pixel in x, per edge.
  std::int32_t b[3];    ///< S step per pixel in y, per edge.
  std::int64_t s0[3];   ///< S at pixel (x0, y0), per edge.
  std::int32_t x0, y0;  ///< First pixel of the bounding box (inclusive), clamped to the screen.
  std::int32_t x1, y1;  ///< Last pixel of the bounding box (inclusive), clamped to the screen.
  float zb;             ///< Depth plane at the centre of pixel (x0, y0).
  float dzdx, dzdy;     ///< Depth plane slopes per pixel.
  float zmin, zmax;     ///< Depth range of the vertices (the plane is clamped to it).
};

/// Snapped screen-space vertex.
struct FixedVertex {
  std::int64_t x, y;  ///< 1/256 pixel.
  float z;            ///< NDC depth.
};

/// Pixel rectangle [x0, x1) x [y0, y1).
struct PixelRect {
  int x0, y0, x1, y1;  ///< Bounds.
};

/// Snaps a guard-band pixel coordinate to 1/256 pixel (subpixel_bits), rounding half away from
/// zero: a truncating conversion (one instruction) rather than std::llround (a libm call).
inline std::int64_t round_to_fixed(double pixels) noexcept {
  const double scaled = pixels * double(1 << subpixel_bits);
  return static_cast<std::int64_t>(scaled + (scaled < 0.0 ? -0.5 : 0.5));
}

/// Floor division for a positive divisor.
inline std::int64_t floor_div(std::int64_t a, std::int64_t d) noexcept {
  const std::int64_t q = a / d;
  return (a % d != 0 && a < 0) ? q - 1 : q;
}

/// Builds a DepthTri from three snapped vertices already in positive orientation (area2 > 0).
/// False when the triangle covers no pixel centre of the width x height screen by its box.
bool setup_depth_triangle(const FixedVertex& v0, const FixedVertex& v1, const FixedVertex& v2, int width,
                          int height, DepthTri& out) noexcept;

/// Rasterises one triangle into the part of the tile `rect` it overlaps. counts == nullptr: depth
/// test and write; otherwise increments counts[y * stride + x] for covered pixels (no depth).
using DepthTileKernel = void (*)(const DepthTri& tri, const PixelRect& rect, float* depth, int stride,
                                 DepthCompare compare, std::uint32_t* counts);

/// Portable reference kernel.
void depth_tile_scalar(const DepthTri& tri, const PixelRect& rect, float* depth, int stride,
                       DepthCompare compare, std::uint32_t* counts);
/// SSE4.1 kernel (compiled with -msse4.1; only call when cpu_has_sse41()).
void depth_tile_sse41(const DepthTri& tri, const PixelRect& rect, float* depth, int stride,
                      DepthCompare compare, std::uint32_t* counts);
/// AVX2 kernel (compiled with -mavx2; only call when cpu_has_avx2()).
void depth_tile_avx2(const DepthTri& tri, const PixelRect& rect, float* depth, int stride,
                     DepthCompare compare, std::uint32_t* counts);

/// Per-block edge classification shared by all kernels: returns false when the block at pixel
/// (bx, by) is outside an edge; otherwise s[e] = S_e at the block origin (valid as 32 bit when
/// edge e is partial) and partial_mask has bit e set for edges that cross the block.
inline bool classify_block(const DepthTri& t, int bx, int by, std::int32_t s[3], int& partial_mask) noexcept {
  partial_mask = 0;
  for (int e = 0; e < 3; ++e) {
    const std::int64_t a = t.a[e], b = t.b[e];
    const std::int64_t sc = t.s0[e] + a * (bx - t.x0) + b * (by - t.y0);
    const std::int64_t lo = sc + (a < 0 ? 7 * a : 0) + (b < 0 ? 7 * b : 0);
    const std::int64_t hi = sc + (a > 0 ? 7 * a : 0) + (b > 0 ? 7 * b : 0);
    if (hi < 0) return false;
    if (lo < 0) {
      partial_mask |= 1 << e;
      s[e] = std::int32_t(sc);
    } else {
      s[e] = 0;
    }
  }
  return true;
}

/// Depth plane at pixel (px, py): (zb + dzdx * fx) + dzdy * fy, clamped; the order every kernel uses.
inline float plane_depth(const DepthTri& t, int px, int py) noexcept {
  const float fx = float(px - t.x0);
  const float fy = float(py - t.y0);
  float z = (t.zb + t.dzdx * fx) + t.dzdy * fy;
  z = z < t.zmin ? t.zmin : z;
  z = z > t.zmax ? t.zmax : z;
  return z;
}

/// Scalar block: used by the reference and by SIMD kernels for blocks cut by the screen border.
void depth_block_scalar(const DepthTri& t, int bx, int by, int cols, int rows, const std::int32_t s[3],
                        int partial_mask, float* depth, int stride, DepthCompare compare,
                        std::uint32_t* counts) noexcept;

}  // namespace cullkit::detail
