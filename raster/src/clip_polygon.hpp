#pragma once
// Internal: Sutherland-Hodgman clipping in homogeneous clip space (notes 4.2) of a convex polygon
// whose vertices are K floats (x, y, z, w, attributes...). Attributes are clipped linearly in clip
// space, which is exact for anything that is affine in clip space (all our attributes).
#include <array>
#include <cstdint>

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
/// `mask`; returns the new vertex count (0 when nothing is left). `tmp` is scratch.
template <int K>
int clip_polygon(std::array<std::array<float, K>, max_clip_vertices>& poly, int n,
                 std::array<std::array<float, K>, max_clip_vertices>& tmp, const ClipPlanes& planes,
                 std::uint32_t mask) noexcept {
  auto* in = &poly;
  auto* out = &tmp;
  for (int p = 0; p < planes.count && n > 0; ++p) {
    if ((mask & (1u << p)) == 0) continue;
    int m = 0;
    for (int i = 0; i < n; ++i) {
      const auto& a = (*in)[i];
      const auto& b = (*in)[(i + 1) % n];
      const float da = planes.distance(p, a.data());
      const float db = planes.distance(p, b.data());
      if (da >= 0.0f) (*out)[m++] = a;  // inside start vertex is kept
      if ((da >= 0.0f) != (db >= 0.0f)) {
        // Intersection computed from the inside vertex towards the outside one, so a shared
        // edge of two triangles produces the same point in both.
        const bool a_in = da >= 0.0f;
        const auto& s = a_in ? a : b;
        const auto& e = a_in ? b : a;
        const float ds = a_in ? da : db;
        const float de = a_in ? db : da;
        const float t = ds / (ds - de);
        auto& v = (*out)[m++];
        for (int k = 0; k < K; ++k) v[k] = s[k] + t * (e[k] - s[k]);
      }
      if (m >= max_clip_vertices) break;
    }
    n = m;
    std::swap(in, out);
  }
  if (in != &poly) {
    for (int i = 0; i < n; ++i) poly[i] = (*in)[i];
  }
  return n;
}

}  // namespace cullkit::detail
