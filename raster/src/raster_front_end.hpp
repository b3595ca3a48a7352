#pragma once
// Internal: the front end both rasterizers (depth_rasterizer.cpp, renderer.cpp) share, so a depth
// image and a picture of the same triangles cover the same pixels: 64 x 64 tiles, the clip planes
// of a viewport (near, far, guard band), trivial reject / accept by outcodes, Sutherland-Hodgman
// clipping in homogeneous clip space, and the perspective divide to screen space with its
// guard-band check.
//
// Clipping works on convex polygons whose vertices are K floats (x, y, z, w, attributes...), with
// cullkit::clip_convex_polygon per plane. Attributes are clipped linearly in clip space, which is
// exact for anything that is affine in clip space (all our attributes).
#include <cullkit/raster/raster_types.hpp>
#include <cullkit/scene/clip_polygon.hpp>

#include <cmath>

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>

namespace cullkit::detail {

/// Tiles are 1 << tile_shift = 64 pixels square: the binning grain of both rasterizers.
inline constexpr int tile_shift = 6;
/// Tile side in pixels.
inline constexpr int tile_size = 1 << tile_shift;
/// Tiles needed to cover `pixels` along one axis.
[[nodiscard]] constexpr int tile_count(int pixels) noexcept {
  return (pixels + tile_size - 1) / tile_size;
}

/// Clip planes as signed distances d(v) = dot(plane, (x, y, z, w)) >= 0 inside.
struct ClipPlanes {
  static constexpr int max_planes = 8;
  std::array<std::array<float, 4>, max_planes> plane{};  ///< Coefficients of x, y, z, w.
  int count{0};                                          ///< Planes in use.

  /// Adds a plane (a x + b y + c z + d w >= 0).
  void add(float a, float b, float c, float d) noexcept { plane[count++] = {a, b, c, d}; }
  /// Signed distance of vertex v against plane i.
  [[nodiscard]] float distance(int i, const float* v) const noexcept {
    const auto& p = plane[i];
    return p[0] * v[0] + p[1] * v[1] + p[2] * v[2] + p[3] * v[3];
  }
  /// Bit i set when v is outside plane i.
  [[nodiscard]] std::uint32_t outcode(const float* v) const noexcept {
    std::uint32_t code = 0;
    for (int i = 0; i < count; ++i) code |= (distance(i, v) < 0.0f ? 1u : 0u) << i;
    return code;
  }
};

/// Standard clip volume with a guard band: near/far (z_min * w <= z <= w), w > tiny, and the side
/// planes |x| <= gx w, |y| <= gy w (gx, gy >= 1 enlarge the view volume to the guard band).
inline ClipPlanes make_clip_planes(float z_min, float gx, float gy) noexcept {
  ClipPlanes p;
  p.add(0, 0, 1, -z_min);  // z - z_min w >= 0 (near)
  p.add(0, 0, -1, 1);      // w - z >= 0 (far)
  p.add(-1, 0, 0, gx);     // gx w - x >= 0
  p.add(1, 0, 0, gx);      // x + gx w >= 0
  p.add(0, -1, 0, gy);     // gy w - y >= 0
  p.add(0, 1, 0, gy);      // y + gy w >= 0
  return p;
}

/// Maximum vertices after clipping a triangle against 8 planes.
inline constexpr int max_clip_vertices = 3 + ClipPlanes::max_planes;

/// Clips the polygon in `poly` (n vertices of K floats) against the planes whose bit is set in
/// `mask` (cullkit::clip_convex_polygon per plane: keeps distance >= 0, crossing points from the
/// inside vertex, so two triangles sharing a clipped edge get the same point); returns the new
/// vertex count, 0 when nothing is left or when rounding made the polygon outgrow the arrays (not
/// seen in practice: a triangle against 8 planes needs at most 11 vertices when convex). `tmp`
/// is scratch.
template <int K>
int clip_polygon(std::array<std::array<float, K>, max_clip_vertices>& poly, int n,
                 std::array<std::array<float, K>, max_clip_vertices>& tmp, const ClipPlanes& planes,
                 std::uint32_t mask) noexcept {
  using Vertex = std::array<float, K>;
  auto* in = &poly;
  auto* out = &tmp;
  std::size_t count = static_cast<std::size_t>(n);
  for (int p = 0; p < planes.count && count > 0; ++p) {
    if ((mask & (1u << p)) == 0) continue;
    count = clip_convex_polygon(std::span<const Vertex>(in->data(), count), std::span<Vertex>(*out),
                                [&](const Vertex& v) { return planes.distance(p, v.data()); });
    if (count == clip_overflow) return 0;
    std::swap(in, out);
  }
  if (in != &poly) {
    for (std::size_t i = 0; i < count; ++i) poly[i] = (*in)[i];
  }
  return static_cast<int>(count);
}

/// Clip planes of a width x height viewport: near and far for NDC z_min, and the guard band in
/// NDC (x_s in [-G, G] <=> x_ndc in [-2G/W - 1, 2G/W - 1]; each axis uses its own side).
inline ClipPlanes make_viewport_clip_planes(float z_min, int width, int height) noexcept {
  const float gx = 2.0f * float(guard_band_pixels) / float(width) - 1.0f;
  const float gy = 2.0f * float(guard_band_pixels) / float(height) - 1.0f;
  return make_clip_planes(z_min, gx, gy);
}

/// Outcome of the trivial tests of one clip-space triangle.
struct TriangleClipTest {
  bool reject{false};     ///< Entirely outside one side of the view volume or one clip plane.
  std::uint32_t clip{0};  ///< Clip planes some vertex is outside (0: draw without clipping).
};

/// Trivial reject against the real view volume's sides (|x|, |y| <= w) and every clip plane, and
/// the planes the triangle must be clipped against. v[k] points at x, y, z, w of vertex k.
inline TriangleClipTest test_triangle(const ClipPlanes& planes, const float* const v[3]) noexcept {
  std::uint32_t all_screen = ~0u, all = ~0u, any = 0;
  for (int k = 0; k < 3; ++k) {
    const float* p = v[k];
    std::uint32_t s = 0;
    s |= p[0] > p[3] ? 1u : 0u;
    s |= p[0] < -p[3] ? 2u : 0u;
    s |= p[1] > p[3] ? 4u : 0u;
    s |= p[1] < -p[3] ? 8u : 0u;
    all_screen &= s;
    const std::uint32_t code = planes.outcode(p);
    all &= code;
    any |= code;
  }
  return {all_screen != 0 || all != 0, any};
}

/// A clip-space vertex after the perspective divide (in double).
struct ScreenPoint {
  double x{0.0}, y{0.0};  ///< Screen position, pixels.
  double inv_w{0.0};      ///< 1 / w.
};

/// Viewport map of clip-space vertex v (x, y, z, w) into `out`: x_s = (x_ndc + 1) W / 2, y_s =
/// (1 - y_ndc) H / 2 when y_down, else (y_ndc + 1) H / 2. False when the point lies beyond twice
/// the guard band, which only degenerate input (w ~ 0 on the clip boundary) reaches after
/// clipping: the caller drops the triangle.
inline bool to_screen(const float* v, int width, int height, bool y_down, ScreenPoint& out) noexcept {
  const double hw = 0.5 * width, hh = 0.5 * height;
  out.inv_w = 1.0 / double(v[3]);
  out.x = (double(v[0]) * out.inv_w + 1.0) * hw;
  const double ndc_y = double(v[1]) * out.inv_w;
  out.y = y_down ? (1.0 - ndc_y) * hh : (ndc_y + 1.0) * hh;
  return std::abs(out.x) <= 2.0 * guard_band_pixels && std::abs(out.y) <= 2.0 * guard_band_pixels;
}

}  // namespace cullkit::detail
