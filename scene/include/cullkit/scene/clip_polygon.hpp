#pragma once
// Sutherland-Hodgman clipping of a convex polygon by one plane: the one clipper of the library
// (homogeneous clipping in the rasterizer, portal polygons against frusta, triangles against
// KD-tree cells, BSP fragments cut by split planes). The vertex type is the caller's (glm vectors,
// arrays of K floats with attributes, structs with tags); so is the plane, given as the vertex's
// signed distance.
//
// Contract, for a polygon v[0..n) and distances d[i] = distance(v[i]):
//  - Side of a vertex: HalfSpace (clip_convex_polygon's default) puts d >= 0 in front and
//    everything else (d < 0, NaN) behind; Slab{eps} puts |d| <= eps on the plane, d > eps in
//    front, d < -eps behind (and NaN on the plane: give it finite distances).
//  - Kept: clip_convex_polygon keeps the front part, vertices in front or on the plane in input
//    order; split_convex_polygon also writes the back part (vertices behind or on the plane).
//    A vertex on the plane goes to both parts and is never cut.
//  - Cut: an edge (v[i], v[i+1 mod n]) with one end in front and the other behind gets one new
//    vertex, cut(v[i], v[i+1], d[i], d[i+1]), placed after v[i] (split: the same value in both
//    parts, so they share the cut edge bit for bit). With HalfSpace a vertex at exactly d = 0
//    followed by one behind is cut at t = 0, which repeats the vertex (a zero-length edge).
//  - Crossing point: CutFromFront (the default) interpolates from the front vertex towards the
//    back one, v = f + (b - f) * t with t = d_f / (d_f - d_b) in [0, 1]: the result does not
//    depend on the edge's direction, so two polygons sharing an edge (which traverse it in
//    opposite directions) get the same point. CutAlongEdge interpolates from v[i] towards
//    v[i+1]: the shared-edge property is lost (the two results can differ in the last bit);
//    the spatial builders and the portal stage use it because their trees and frusta were
//    built that way. A NaN or infinite distance gives a non-finite point: callers either reject
//    such input first or drop non-finite output (the rasterizer's guard-band test).
//  - Output bound: for a convex polygon in exact arithmetic at most n + 1 vertices (one side of
//    a line meets the boundary twice); rounding can make a nearly degenerate polygon non-convex,
//    and then every edge may add one: at most 2 n (clip_output_bound). When the output span is
//    too small the functions return clip_overflow and the output is unspecified; they never
//    write past the span.
//  - Cost: one distance per vertex, one cut per crossing edge, no allocation.
//  - Bits: the interpolation is written as separate multiply and add; include this header only
//    from files built without FMA contraction (no -mfma), or the inline copies the linker keeps
//    could differ between modules.
#include <glm/glm.hpp>

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

namespace cullkit {

/// Returned by the clippers when the result does not fit the output span.
inline constexpr std::size_t clip_overflow = static_cast<std::size_t>(-1);

/// Upper bound of the output size for an n-gon (any rounding; n + 1 for an exactly convex input).
[[nodiscard]] constexpr std::size_t clip_output_bound(std::size_t n) noexcept {
  return 2 * n;
}

/// Where a vertex lies relative to the clip plane.
enum class ClipSide : std::int8_t {
  back = -1,  ///< Dropped by the clip, kept by the back part of a split.
  on = 0,     ///< Kept by both parts, never cut.
  front = 1,  ///< Kept.
};

/// Side rule without an on-plane band: d >= 0 is front, anything else (d < 0, NaN) is back.
struct HalfSpace {
  /// Side of a signed distance.
  [[nodiscard]] constexpr ClipSide operator()(float d) const noexcept {
    return d >= 0.0f ? ClipSide::front : ClipSide::back;
  }
};

/// Side rule with an on-plane band |d| <= eps (vertices the plane passes through within eps).
struct Slab {
  float eps{0.0f};  ///< Half-width of the band (>= 0).
  /// Side of a signed distance.
  [[nodiscard]] constexpr ClipSide operator()(float d) const noexcept {
    return d > eps ? ClipSide::front : (d < -eps ? ClipSide::back : ClipSide::on);
  }
};

/// from + (to - from) * t for glm vectors (per component, no fused operations).
template <class V>
[[nodiscard]] constexpr V interpolate(const V& from, const V& to, float t) noexcept {
  return from + (to - from) * t;
}

/// from + (to - from) * t per float, for vertices of K floats (clip position plus attributes).
template <std::size_t K>
[[nodiscard]] constexpr std::array<float, K> interpolate(const std::array<float, K>& from,
                                                         const std::array<float, K>& to, float t) noexcept {
  std::array<float, K> v{};
  for (std::size_t k = 0; k < K; ++k) v[k] = from[k] + (to[k] - from[k]) * t;
  return v;
}

/// Crossing point interpolated from the front vertex towards the back one (direction-free).
struct CutFromFront {
  /// Point where edge (a, b) with distances (da, db) of opposite signs meets the plane.
  template <class V>
  [[nodiscard]] constexpr V operator()(const V& a, const V& b, float da, float db) const noexcept {
    // The front vertex has the larger distance for either side rule; NaN picks b, and any NaN
    // makes t NaN whichever end starts.
    if (da > db) return interpolate(a, b, da / (da - db));
    return interpolate(b, a, db / (db - da));
  }
};

/// Crossing point interpolated from the edge's first vertex towards its second.
struct CutAlongEdge {
  /// Point where edge (a, b) with distances (da, db) of opposite signs meets the plane.
  template <class V>
  [[nodiscard]] constexpr V operator()(const V& a, const V& b, float da, float db) const noexcept {
    return interpolate(a, b, da / (da - db));
  }
};

namespace detail {
/// Sutherland-Hodgman over one plane; writes the back part only when `Split`.
template <bool Split, class V, class Distance, class Side, class Cut>
[[nodiscard]] bool sutherland_hodgman(std::span<const V> in, std::span<V> front, std::span<V> back,
                                      std::size_t& nf, std::size_t& nb, Distance& distance, Side side,
                                      Cut& cut) {
  nf = nb = 0;
  const std::size_t n = in.size();
  if (n == 0) return true;
  // Each distance is computed once; the first is reused by the closing edge.
  const float d_first = distance(in[0]);
  const ClipSide s_first = side(d_first);
  float da = d_first;
  ClipSide sa = s_first;
  for (std::size_t i = 0; i < n; ++i) {
    const V& a = in[i];
    const bool last = i + 1 == n;
    const V& b = last ? in[0] : in[i + 1];
    const float db = last ? d_first : distance(b);
    const ClipSide sb = last ? s_first : side(db);
    if (sa != ClipSide::back) {
      if (nf == front.size()) return false;
      front[nf++] = a;
    }
    if (Split && sa != ClipSide::front) {
      if (nb == back.size()) return false;
      back[nb++] = a;
    }
    if ((sa == ClipSide::front && sb == ClipSide::back) || (sa == ClipSide::back && sb == ClipSide::front)) {
      if (nf == front.size() || (Split && nb == back.size())) return false;
      front[nf] = cut(a, b, da, db);
      if (Split) back[nb++] = front[nf];
      ++nf;
    }
    da = db;
    sa = sb;
  }
  return true;
}
}  // namespace detail

/// Clips convex polygon `in` to the front of the plane `distance(vertex) -> float` under `side`
/// (HalfSpace: keeps distance >= 0), writing into `out` (not overlapping `in`). Returns the
/// vertex count (0: nothing left) or clip_overflow when the result does not fit `out`.
template <class V, class Distance, class Side = HalfSpace, class Cut = CutFromFront>
[[nodiscard]] std::size_t clip_convex_polygon(std::span<const V> in, std::span<V> out, Distance&& distance,
                                              Side side = {}, Cut cut = {}) {
  std::size_t nf = 0, nb = 0;
  if (!detail::sutherland_hodgman<false>(in, out, std::span<V>{}, nf, nb, distance, side, cut))
    return clip_overflow;
  return nf;
}

/// Splits convex polygon `in` by the plane `distance(vertex) -> float` under `side`: the front
/// part into `front`, the back part into `back` (neither overlapping `in`), with the counts in
/// `front_count` and `back_count`. Returns false when a part does not fit its span (counts then
/// unspecified).
template <class V, class Distance, class Side, class Cut = CutFromFront>
[[nodiscard]] bool split_convex_polygon(std::span<const V> in, std::span<V> front, std::span<V> back,
                                        std::size_t& front_count, std::size_t& back_count,
                                        Distance&& distance, Side side, Cut cut = {}) {
  return detail::sutherland_hodgman<true>(in, front, back, front_count, back_count, distance, side, cut);
}

}  // namespace cullkit
