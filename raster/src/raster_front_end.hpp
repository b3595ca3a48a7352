#pragma once
// Internal: Sutherland-Hodgman clipping in homogeneous clip space of a convex polygon whose
// vertices are K floats (x, y, z, w, attributes...), with cullkit::clip_convex_polygon per plane.
// Attributes are clipped linearly in clip space, which is exact for anything that is affine in
// clip space (all our attributes).
#include <cullkit/scene/clip_polygon.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>

namespace cullkit::detail {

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

}  // namespace cullkit::detail
