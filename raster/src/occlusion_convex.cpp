// OcclusionBuffer::draw_convex(): a closed convex mesh drawn as one solid instead of triangle by
// triangle, so no pixel is lost along its shared edges and vertices, and set up once instead of
// once per triangle.
//
// Why it is conservative. Let K be the intersection of the inner half-spaces of every face plane
// of a closed, consistently oriented mesh (build_convex_occluder checks both exactly). From a
// point x inside K every ray leaves each face plane it meets from the inner side, so it crosses
// the surface in one direction only; the winding number of x is then the crossing count along
// any ray, the same for all rays, hence at least one (some ray meets the surface). In particular
// the segment from x to the eye crosses the surface (every crossing lies in the convex hull of
// the vertices, which lies beyond the near plane, so in front of the eye), so every point of K is
// hidden, and so is every point behind K on a view ray. For a convex mesh K is the solid itself.
//
// Per screen point p, with s = 1/depth along the view ray and each plane's inverse depth
// i_f(p) (affine in screen space, Olano and Greer 1997): the ray is inside a plane the eye lies
// outside of (a front plane) for s <= i_f(p), and inside a plane the eye lies inside of (a back
// plane) for s >= i_b(p); this holds for rays running away from or parallel to a plane too,
// where i_f <= 0 or i_b <= 0. So the ray meets K exactly where min_f i_f(p) > 0 and
// min_f i_f(p) >= i_b(p) for every back plane b, and enters it at s = min_f i_f(p). A pixel square
// is covered when every affine difference i_f - i_b is >= 0 over the whole square (its worst
// corner) and the front planes' lower bound is positive; its depth bound is the smallest front
// lower bound over the square, never below 1/(farthest vertex depth) (K lies in the convex hull
// of the vertices).
//
// Rounding: clip coordinates are computed in double from the float inputs and never rounded to
// float, the planes' error bounds (make_plane) carry into the edges, and the float margins are
// those of the triangle setup (occlusion_setup_math.hpp). Each plane is set up from one vertex and
// two edge vectors transformed as model-space differences (make_plane_from_edges), so a small far
// face keeps a bounded relative error instead of being declined. Which side of a plane the eye lies on
// comes from the sign of det[v0 v1 v2] of the plane's clip (x, y, w) vertices times the sign of
// the determinant of the matrix's (x, y, w) rows: with the eye E mapped to (0, 0, 0), v_i =
// L (P_i - E) and det[P0 - E, P1 - E, P2 - E] < 0 exactly when the eye lies outside.
#include "occlusion_setup.hpp"
#include "occlusion_setup_math.hpp"

#include <cullkit/raster/depth_rasterizer.hpp>
#include <cullkit/raster/occlusion_buffer.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace cullkit {
namespace {

using namespace detail;

OcclusionConvexKernel pick_convex_kernel(SimdLevel level) noexcept {
  switch (level) {
    case SimdLevel::avx512:
      return occlusion_convex_tile_avx512;
    case SimdLevel::avx2:
      return occlusion_convex_tile_avx2;
    case SimdLevel::sse41:
      return occlusion_convex_tile_sse41;
    default:
      return occlusion_convex_tile_scalar;
  }
}

// The largest plane count draw_convex() sets up (build_convex_occluder keeps at most 32).
constexpr std::size_t max_planes = 32;
constexpr int tile_pixels = OcclusionBuffer::tile_size * OcclusionBuffer::tile_size;

}  // namespace

RasterStatus OcclusionBuffer::draw_convex(const glm::mat4& m, std::span<const glm::vec3> vertices,
                                          std::span<const std::uint32_t> planes,
                                          std::span<const std::uint32_t> adjacent) {
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) {
      if (!std::isfinite(m[c][r])) return RasterStatus::non_finite_input;
    }
  }
  if (planes.size() % 3 != 0) return RasterStatus::bad_index;
  for (const std::uint32_t i : planes) {
    if (i >= vertices.size()) return RasterStatus::bad_index;
  }
  const std::size_t plane_count = planes.size() / 3;
  if (!adjacent.empty() && adjacent.size() != plane_count) return RasterStatus::bad_index;
  if (mode_ != OcclusionProjection::perspective || plane_count < 4 || plane_count > max_planes ||
      vertices.size() > 4096) {
    return RasterStatus::declined;
  }
  const double W = width_, H = height_;
  const double extent_x = tiles_x_ * tile_size, extent_y = tiles_y_ * tile_size;
  const double near = static_cast<double>(near_) * (1.0 + 1e-6);
  const glm::dmat4 dm(m);
  // Every vertex beyond the near plane (then so is the hull, and the eye lies outside it), its depth
  // range and its screen box.
  double min_w = std::numeric_limits<double>::infinity(), max_w = 0.0;
  double sx0 = std::numeric_limits<double>::infinity(), sy0 = sx0, sx1 = -sx0, sy1 = -sx0;
  for (const glm::vec3& v : vertices) {
    const glm::dvec4 c = dm * glm::dvec4(glm::dvec3(v), 1.0);
    if (!(c.w >= near) || !std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.w)) {
      return RasterStatus::declined;
    }
    min_w = std::min(min_w, c.w), max_w = std::max(max_w, c.w);
    // One division (the pixel box below has a pixel of margin for the extra rounding).
    const double inv_w = 1.0 / c.w;
    const double x = (c.x * inv_w + 1.0) * 0.5 * W, y = (1.0 - c.y * inv_w) * 0.5 * H;
    sx0 = std::min(sx0, x), sx1 = std::max(sx1, x), sy0 = std::min(sy0, y), sy1 = std::max(sy1, y);
  }
  // Pixels the projection touches (one of margin); none on screen: nothing to draw.
  const int px0 = std::max(0, static_cast<int>(std::floor(std::clamp(sx0, -2.0, W + 2.0))) - 1);
  const int py0 = std::max(0, static_cast<int>(std::floor(std::clamp(sy0, -2.0, H + 2.0))) - 1);
  const int px1 = std::min(width_ - 1, static_cast<int>(std::ceil(std::clamp(sx1, -2.0, W + 2.0))));
  const int py1 = std::min(height_ - 1, static_cast<int>(std::ceil(std::clamp(sy1, -2.0, H + 2.0))));
  if (px0 > px1 || py0 > py1) return RasterStatus::ok;
  // Hidden already: nothing it writes exceeds 1 / (nearest vertex depth) (see below), so when
  // every tile of its box is at least that near it changes no pixel; its setup is skipped.
  if (hidden_behind(px0, py0, px1, py1, min_w)) {
    ++stats_.hidden;
    return RasterStatus::ok;
  }
  // Orientation of the matrix's (x, y, w) rows over model space (column-major m[col][row]).
  const auto at = [&](int row, int col) { return dm[col][row]; };
  const int rows[3] = {0, 1, 3};
  const double det_l = at(rows[0], 0) * (at(rows[1], 1) * at(rows[2], 2) - at(rows[1], 2) * at(rows[2], 1)) -
                       at(rows[0], 1) * (at(rows[1], 0) * at(rows[2], 2) - at(rows[1], 2) * at(rows[2], 0)) +
                       at(rows[0], 2) * (at(rows[1], 0) * at(rows[2], 1) - at(rows[1], 1) * at(rows[2], 0));
  if (!(std::fabs(det_l) > 0.0) || !std::isfinite(det_l)) return RasterStatus::declined;

  PlaneSetup setup[max_planes];
  bool front[max_planes];
  int fronts = 0;
  // The (x, y, w) rows of the matrix and of its absolute values, for the planes' clip vertex,
  // edge vectors and the magnitudes their rounding is bounded by.
  const auto row_of = [&](const glm::dvec3& v, double t, bool absolute) {
    H3 r{0.0, 0.0, 0.0};
    double* out[3] = {&r.x, &r.y, &r.w};
    for (int i = 0; i < 3; ++i) {
      const auto mm = [&](int col) { return absolute ? std::fabs(at(rows[i], col)) : at(rows[i], col); };
      *out[i] = mm(0) * v.x + mm(1) * v.y + mm(2) * v.z + mm(3) * t;
    }
    return r;
  };
  for (std::size_t k = 0; k < plane_count; ++k) {
    // The plane from its first vertex and the model-space edges to the other two (see
    // make_plane_from_edges: a small far face is as well conditioned as a near one).
    const glm::dvec3 v0(vertices[planes[3 * k]]);
    const glm::dvec3 d1 = glm::dvec3(vertices[planes[3 * k + 1]]) - v0;
    const glm::dvec3 d2 = glm::dvec3(vertices[planes[3 * k + 2]]) - v0;
    const H3 p0 = row_of(v0, 1.0, false), e1 = row_of(d1, 0.0, false), e2 = row_of(d2, 0.0, false);
    const H3 p0_mag = row_of(glm::abs(v0), 1.0, true);
    const H3 e1_mag = row_of(glm::abs(d1), 0.0, true), e2_mag = row_of(glm::abs(d2), 0.0, true);
    // A plane seen edge-on has no inverse-depth function: leave the mesh to the triangles.
    if (!make_plane_from_edges(p0, e1, e2, p0_mag, e1_mag, e2_mag, W, H, extent_x, extent_y, setup[k])) {
      return RasterStatus::declined;
    }
    // Twice the bound, as a margin on the input roundings' analysis.
    setup[k].error *= 2.0;
    front[k] = setup[k].det * det_l < 0.0;
    fronts += front[k] ? 1 : 0;
  }
  if (fronts == 0 || fronts > occlusion_convex_max_fronts) return RasterStatus::declined;

  OcclusionConvex cv;
  EdgeSetup edges[occlusion_convex_max_edges];
  for (std::size_t f = 0; f < plane_count; ++f) {
    if (!front[f]) continue;
    cv.front[cv.front_count++] = to_float_plane(setup[f], 0.0, 1.0 / near, extent_x, extent_y, 0.0);
    for (std::size_t b = 0; b < plane_count; ++b) {
      // Only the silhouette's pairs when the adjacency is known: the projection of a convex solid
      // is the convex polygon bounded by its silhouette edges, each between a front face and a
      // back face meeting there, so the other pairs' tests are implied by these.
      if (front[b] || (!adjacent.empty() && ((adjacent[f] >> b) & 1u) == 0)) continue;
      // i_f - i_b >= 0 over the square: the ray is inside plane b where it enters.
      PixelLine line{setup[f].f.a - setup[b].f.a, setup[f].f.b - setup[b].f.b, setup[f].f.c - setup[b].f.c};
      const double error = setup[f].error + setup[b].error;
      const double s = std::fabs(line.a) + std::fabs(line.b);
      if (!(s > 1e-300 * std::fabs(line.c))) {
        if (line.c - error > 0.0) continue;  // holds over the whole screen
        return RasterStatus::declined;
      }
      if (cv.edge_count == occlusion_convex_max_edges) return RasterStatus::declined;
      EdgeSetup e = make_edge(line, extent_x, extent_y, 0.0);
      e.c_in -= error / s;
      e.c_out += error / s;
      edges[cv.edge_count] = e;
      cv.edge[cv.edge_count++] = to_float(e);
    }
  }
  cv.floor = detail::float_at_most(1.0 / max_w);
  ++stats_.convex_draws;

  // Nothing it writes exceeds 1 / (nearest vertex depth): tiles already at least that near are
  // skipped (the result is the same).
  const double nearest_inv = 1.0 / min_w * (1.0 + 1e-6);
  const OcclusionConvexKernel kernel = pick_convex_kernel(simd_);
  constexpr double last = tile_size - 1;
  // Per edge, in lanes of two (SSE2, x86-64's baseline; an odd count padded with an edge that
  // neither rejects nor is active: a = b = 0, offsets 1): the tile's lower-left value
  // a x_lo + b y_lo, plus the best corner's offset (< 0: every pixel square outside) and the
  // worst corner's (not >= 0: the kernel tests the edge per pixel). The same operations per
  // edge as a scalar loop, so the same classification.
  alignas(16) double edge_a[occlusion_convex_max_edges], edge_b[occlusion_convex_max_edges];
  alignas(16) double best_offset[occlusion_convex_max_edges], worst_offset[occlusion_convex_max_edges];
  const int lanes = (cv.edge_count + 1) & ~1;
  for (int i = 0; i < lanes; ++i) {
    if (i == cv.edge_count) {
      edge_a[i] = edge_b[i] = 0.0, best_offset[i] = worst_offset[i] = 1.0;
      continue;
    }
    const EdgeSetup& e = edges[i];
    edge_a[i] = e.a, edge_b[i] = e.b;
    best_offset[i] = std::max(e.a, 0.0) * last + std::max(e.b, 0.0) * last + e.c_out;
    worst_offset[i] = std::min(e.a, 0.0) * last + std::min(e.b, 0.0) * last + e.c_in;
  }
  for (int ty = py0 / tile_size; ty <= py1 / tile_size; ++ty) {
    const double y_lo = ty * tile_size;
#if defined(__SSE2__)
    __m128d row_b[occlusion_convex_max_edges / 2];
    for (int i = 0; i < lanes; i += 2) row_b[i / 2] = _mm_mul_pd(_mm_load_pd(edge_b + i), _mm_set1_pd(y_lo));
#endif
    for (int tx = px0 / tile_size; tx <= px1 / tile_size; ++tx) {
      const std::size_t t =
          static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles_x_) + static_cast<std::size_t>(tx);
      if (nearest_inv <= static_cast<double>(tile_min_[t])) continue;
      const double x_lo = tx * tile_size;
      std::uint32_t active = 0, rejected = 0;
#if defined(__SSE2__)
      const __m128d x = _mm_set1_pd(x_lo), zero = _mm_setzero_pd();
      for (int i = 0; i < lanes; i += 2) {
        const __m128d v = _mm_add_pd(_mm_mul_pd(_mm_load_pd(edge_a + i), x), row_b[i / 2]);
        rejected |= static_cast<std::uint32_t>(
            _mm_movemask_pd(_mm_cmplt_pd(_mm_add_pd(v, _mm_load_pd(best_offset + i)), zero)));
        active |= static_cast<std::uint32_t>(
                      _mm_movemask_pd(_mm_cmpnge_pd(_mm_add_pd(v, _mm_load_pd(worst_offset + i)), zero)))
                  << i;
      }
#else
      for (int i = 0; i < lanes; ++i) {
        const double v = edge_a[i] * x_lo + edge_b[i] * y_lo;
        rejected |= static_cast<std::uint32_t>(v + best_offset[i] < 0.0);
        active |= static_cast<std::uint32_t>(!(v + worst_offset[i] >= 0.0)) << i;
      }
#endif
      if (rejected != 0) continue;
      touch_tile(t);
      tile_min_[t] =
          kernel(cv, active, tx * tile_size, ty * tile_size, inverse_depth_.data() + t * tile_pixels);
      ++stats_.tiles_touched;
    }
  }
  return RasterStatus::ok;
}

}  // namespace cullkit
