// Conservative tiled occlusion buffer (contract in occlusion_buffer.hpp): double-precision
// clipping and setup, float tile kernels (occlusion_kernel_*.cpp), tile-level minimum for the
// rectangle tests.
#include "depth_readback.hpp"
#include "occludee_threshold.hpp"
#include "occlusion_prefilter.hpp"
#include "occlusion_setup.hpp"
#include "occlusion_setup_math.hpp"
#include "occlusion_tile_clear.hpp"

#include <cullkit/raster/depth_rasterizer.hpp>
#include <cullkit/raster/occlusion_buffer.hpp>
#include <cullkit/scene/clip_polygon.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>

namespace cullkit {
namespace {

using detail::abs_dot;
using detail::cross;
using detail::EdgeSetup;
using detail::error_factor;
using detail::float_eps;
using detail::H3;
using detail::make_edge;
using detail::make_plane;
using detail::OcclusionEdge;
using detail::OcclusionPlane;
using detail::OcclusionTriangle;
using detail::PixelLine;
using detail::PlaneSetup;
using detail::to_float;
using detail::to_float_plane;
using detail::to_pixels;

constexpr float inf = std::numeric_limits<float>::infinity();
constexpr int tile_pixels = OcclusionBuffer::tile_size * OcclusionBuffer::tile_size;
using detail::occludee_threshold;
// Relative error of a drawn clip coordinate against the exact m * p: one rounding to float of
// the double product (transformed()), a few more through the orthographic encoding; 8 x 2^-24.
// Caller-given clip coordinates (draw_clip) are exact, so this over-covers them.
constexpr double clip_relative_error = 8.0 / 16777216.0;

inline bool finite4(const glm::vec4& v) noexcept {
#if defined(__SSE2__)
  // Finite when no component has the all-ones exponent of inf and NaN: one mask and compare
  // of the four (this runs several times per triangle).
  static_assert(sizeof(glm::vec4) == 16);
  const __m128i bits = _mm_loadu_si128(reinterpret_cast<const __m128i*>(&v));
  const __m128i exponent = _mm_set1_epi32(0x7f800000);
  return _mm_movemask_epi8(_mm_cmpeq_epi32(_mm_and_si128(bits, exponent), exponent)) == 0;
#else
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && std::isfinite(v.w);
#endif
}

// floor and ceil of a finite value already clamped to a small range (|v| < 2^31), inline: on
// the x86-64 baseline the library calls cost more than the rest of a triangle's pixel box.
inline int floor_small(double v) noexcept {
  const int t = static_cast<int>(v);
  return t - (static_cast<double>(t) > v ? 1 : 0);
}
inline int ceil_small(double v) noexcept {
  const int t = static_cast<int>(v);
  return t + (static_cast<double>(t) < v ? 1 : 0);
}

// Orthographic re-encoding of the normalised depth t: w' = 1 / (4 - t), or -1 past t = 3.5.
inline float ortho_encoded_w(float z_ndc, bool reversed) noexcept {
  const float t = reversed ? 1.0f - z_ndc : (z_ndc + 1.0f) * 0.5f;
  if (!(t < 3.5f)) return -1.0f;
  return 1.0f / (4.0f - t);
}

// The smallest clip w of a triangle's vertices and of the neighbours' vertices its coverage may
// rely on (finite, beyond the near plane): 1 / it bounds every inverse depth a draw of the
// triangle stores.
double nearest_vertex_w(const glm::vec4* v, const glm::vec4* opp, const bool* has_opp, double near) noexcept {
  double w =
      std::min({static_cast<double>(v[0].w), static_cast<double>(v[1].w), static_cast<double>(v[2].w)});
  for (int e = 0; e < 3; ++e) {
    if (has_opp[e] && finite4(opp[e]) && opp[e].w >= near) w = std::min(w, static_cast<double>(opp[e].w));
  }
  return w;
}

// Pixel bounding box of the region where all `lines` (pixel coordinates) are >= 0 inside the
// screen rectangle: the rectangle clipped by each half-plane (small, well-scaled coordinates).
bool region_bounds(const PixelLine* lines, int count, double W, double H, int& px0, int& py0, int& px1,
                   int& py1) noexcept {
  // Each clip at most doubles the vertex count (clip_output_bound): 4 lines from 4 corners fit.
  std::array<glm::vec2, 64> poly[2];
  const float fw = static_cast<float>(W), fh = static_cast<float>(H);
  poly[0][0] = {0.0f, 0.0f}, poly[0][1] = {fw, 0.0f}, poly[0][2] = {fw, fh}, poly[0][3] = {0.0f, fh};
  std::size_t n = 4;
  int cur = 0;
  for (int k = 0; k < count && n > 0; ++k) {
    const PixelLine& l = lines[k];
    // A small outward tolerance: the box only limits which tiles are visited.
    const double slack = 1e-3 * (std::fabs(l.a) + std::fabs(l.b));
    n = clip_convex_polygon(
        std::span<const glm::vec2>(poly[cur].data(), n),
        std::span<glm::vec2>(poly[1 - cur].data(), std::min(poly[1 - cur].size(), clip_output_bound(n))),
        [&](const glm::vec2& v) { return static_cast<float>(l.a * v.x + l.b * v.y + l.c + slack); });
    if (n == clip_overflow) return false;
    cur = 1 - cur;
  }
  if (n < 3) return false;
  double xmin = W, xmax = 0, ymin = H, ymax = 0;
  for (std::size_t i = 0; i < n; ++i) {
    xmin = std::min(xmin, static_cast<double>(poly[cur][i].x)),
    xmax = std::max(xmax, static_cast<double>(poly[cur][i].x));
    ymin = std::min(ymin, static_cast<double>(poly[cur][i].y)),
    ymax = std::max(ymax, static_cast<double>(poly[cur][i].y));
  }
  px0 = std::max(0, floor_small(xmin));
  py0 = std::max(0, floor_small(ymin));
  px1 = std::min(static_cast<int>(W) - 1, ceil_small(xmax) - 1);
  py1 = std::min(static_cast<int>(H) - 1, ceil_small(ymax) - 1);
  return px0 <= px1 && py0 <= py1;
}

detail::OcclusionTileKernel pick_kernel(SimdLevel level) noexcept {
  switch (level) {
    case SimdLevel::avx512:
      return detail::occlusion_tile_avx512;
    case SimdLevel::avx2:
      return detail::occlusion_tile_avx2;
    case SimdLevel::sse41:
      return detail::occlusion_tile_sse41;
    default:
      return detail::occlusion_tile_scalar;
  }
}

}  // namespace

OcclusionProjection occlusion_projection(const glm::mat4& m, DepthConvention depth) noexcept {
  const bool perspective = std::fabs(m[0][3]) + std::fabs(m[1][3]) + std::fabs(m[2][3]) > 0.0f;
  if (perspective) return OcclusionProjection::perspective;
  return depth == DepthConvention::reversed ? OcclusionProjection::orthographic_reversed
                                            : OcclusionProjection::orthographic_standard;
}

glm::vec4 encode_occlusion_clip(const glm::vec4& c, OcclusionProjection mode) noexcept {
  if (mode == OcclusionProjection::perspective) return c;
  const float we = ortho_encoded_w(c.z / c.w, mode == OcclusionProjection::orthographic_reversed);
  if (!(we > 0.0f)) return {0.0f, 0.0f, 0.0f, -1.0f};
  return {c.x / c.w * we, c.y / c.w * we, 0.0f, we};
}

ProjectedBox project_box(const glm::mat4& vp, const Aabb& b, float near, int w, int h,
                         OcclusionProjection mode) noexcept {
  ProjectedBox r;
  r.nearest = inf;
  // The corners in double: the products of the float matrix and box are exact, so the corners'
  // screen positions are exact to double rounding, and the rectangle needs no pixel of margin.
  const glm::dmat4 m(vp);
  const glm::dvec4 base = m * glm::dvec4(glm::dvec3(b.min), 1.0);
  const glm::dvec4 ex = m[0] * (static_cast<double>(b.max.x) - b.min.x);
  const glm::dvec4 ey = m[1] * (static_cast<double>(b.max.y) - b.min.y);
  const glm::dvec4 ez = m[2] * (static_cast<double>(b.max.z) - b.min.z);
  // Corner i = base + (i & 1) ex + (i & 2) ey + (i & 4) ez, summed in that order: seven
  // additions per coordinate build all eight.
  const auto corners = [](double b, double x, double y, double z, double* c) {
    c[0] = b, c[1] = b + x;
    c[2] = c[0] + y, c[3] = c[1] + y;
    for (int i = 0; i < 4; ++i) c[4 + i] = c[i] + z;
  };
  double cx[8], cy[8], cw[8], d[8];
  corners(base.x, ex.x, ey.x, ez.x, cx);
  corners(base.y, ex.y, ey.y, ez.y, cy);
  corners(base.w, ex.w, ey.w, ez.w, cw);
  for (int i = 0; i < 8; ++i) d[i] = cw[i];
  if (mode != OcclusionProjection::perspective) {
    const bool reversed = mode == OcclusionProjection::orthographic_reversed;
    double cz[8];
    corners(base.z, ex.z, ey.z, ez.z, cz);
    for (int i = 0; i < 8; ++i) d[i] = ortho_encoded_w(static_cast<float>(cz[i] / cw[i]), reversed);
  }
  bool crosses = false;
  double nearest = std::numeric_limits<double>::infinity();
  double xmin = nearest, ymin = nearest, xmax = -nearest, ymax = -nearest;
  const double half_w = 0.5 * w, half_h = 0.5 * h;
  // One division per corner (two roundings of x / w instead of one: far below the slack).
#if defined(__SSE2__)
  // Two corners per SSE2 vector (x86-64's baseline): the same operations as the loop below.
  {
    const __m128d zero = _mm_setzero_pd(), one = _mm_set1_pd(1.0), near2 = _mm_set1_pd(near);
    const __m128d hw = _mm_set1_pd(half_w), hh = _mm_set1_pd(half_h);
    __m128d bad = zero, lo_x = _mm_set1_pd(xmin), hi_x = _mm_set1_pd(xmax), lo_y = lo_x, hi_y = hi_x,
            near_d = lo_x;
    for (int i = 0; i < 8; i += 2) {
      const __m128d vw = _mm_loadu_pd(cw + i), vd = _mm_loadu_pd(d + i);
      // Not (w > 0 and d > near), NaN included.
      bad = _mm_or_pd(bad, _mm_cmpngt_pd(vw, zero));
      bad = _mm_or_pd(bad, _mm_cmpngt_pd(vd, near2));
      near_d = _mm_min_pd(vd, near_d);
      const __m128d inv = _mm_div_pd(one, vw);
      const __m128d sx = _mm_mul_pd(_mm_add_pd(_mm_mul_pd(_mm_loadu_pd(cx + i), inv), one), hw);
      const __m128d sy = _mm_mul_pd(_mm_sub_pd(one, _mm_mul_pd(_mm_loadu_pd(cy + i), inv)), hh);
      lo_x = _mm_min_pd(sx, lo_x), hi_x = _mm_max_pd(sx, hi_x);
      lo_y = _mm_min_pd(sy, lo_y), hi_y = _mm_max_pd(sy, hi_y);
    }
    const auto lane_min = [](__m128d v) { return _mm_cvtsd_f64(_mm_min_sd(v, _mm_unpackhi_pd(v, v))); };
    const auto lane_max = [](__m128d v) { return _mm_cvtsd_f64(_mm_max_sd(v, _mm_unpackhi_pd(v, v))); };
    crosses = _mm_movemask_pd(bad) != 0;
    nearest = lane_min(near_d);
    xmin = lane_min(lo_x), xmax = lane_max(hi_x), ymin = lane_min(lo_y), ymax = lane_max(hi_y);
  }
#else
  for (int i = 0; i < 8; ++i) {
    crosses |= !(cw[i] > 0.0) | !(d[i] > near);
    nearest = d[i] < nearest ? d[i] : nearest;
    const double inv_w = 1.0 / cw[i];
    const double sx = (cx[i] * inv_w + 1.0) * half_w;
    const double sy = (1.0 - cy[i] * inv_w) * half_h;
    xmin = sx < xmin ? sx : xmin, xmax = sx > xmax ? sx : xmax;
    ymin = sy < ymin ? sy : ymin, ymax = sy > ymax ? sy : ymax;
  }
#endif
  if (crosses || !std::isfinite(xmin + xmax + ymin + ymax)) {
    r.crosses_near = true;
    return r;
  }
  // Rounded down: never farther than the nearest corner (the occludee test's relative margin
  // covers the orthographic encoding's float rounding).
  r.nearest = detail::float_at_most(nearest);
  const double fw = w, fh = h;
  if (!(xmax >= 0.0 && ymax >= 0.0 && xmin < fw && ymin < fh)) {
    r.offscreen = true;
    return r;
  }
  r.area = static_cast<float>((std::min(xmax, fw) - std::max(xmin, 0.0)) *
                              (std::min(ymax, fh) - std::max(ymin, 0.0)) / (fw * fh));
  // Every pixel the projection touches (a pixel's square is [x, x + 1)), widened by far more
  // than the double rounding of the corners.
  const double slack = 1e-6 + 1e-12 * (std::fabs(xmin) + std::fabs(xmax) + std::fabs(ymin) + std::fabs(ymax));
  const auto pixel = [](double v, int limit) {
    // floor() of a value clamped to [-1, limit], inline (the library call costs more than the rest).
    const double c = std::clamp(v, -1.0, static_cast<double>(limit));
    const int t = static_cast<int>(c);
    return t - (c < static_cast<double>(t) ? 1 : 0);
  };
  r.rect.x0 = std::clamp(pixel(xmin - slack, w), 0, w - 1);
  r.rect.x1 = std::clamp(pixel(xmax + slack, w), 0, w - 1);
  r.rect.y0 = std::clamp(pixel(ymin - slack, h), 0, h - 1);
  r.rect.y1 = std::clamp(pixel(ymax + slack, h), 0, h - 1);
  return r;
}

OcclusionBuffer::OcclusionBuffer() = default;

RasterStatus OcclusionBuffer::resize(int width, int height, SimdLevel simd) {
  if (width < 1 || height < 1 || width > 4096 || height > 4096) return RasterStatus::bad_argument;
  width_ = width, height_ = height;
  tiles_x_ = (width + tile_size - 1) / tile_size;
  tiles_y_ = (height + tile_size - 1) / tile_size;
  simd_ = resolve_simd_level(simd);
  const std::size_t tiles = static_cast<std::size_t>(tiles_x_) * static_cast<std::size_t>(tiles_y_);
  inverse_depth_.assign(tiles * tile_pixels, 0.0f);
  tile_min_.assign(tiles, 0.0f);
  tile_dirty_.assign(tiles, 0);
  union_winding_.assign(static_cast<std::size_t>(width + 1) * static_cast<std::size_t>(height), 0);
  union_dirty_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0);
  union_bound_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0.0f);
  return begin(near_, mode_);
}

void OcclusionBuffer::reserve_vertices(std::size_t count) {
  if (clip_.size() < count) {
    clip_.resize(count);
    stamp_.resize(count, 0);
    union_screen_.resize(count);
    union_screen_stamp_.resize(count, 0);
  }
}

void OcclusionBuffer::reserve_triangles(std::size_t count) {
  if (union_side_.size() < count) union_side_.resize(count);
}

RasterStatus OcclusionBuffer::begin(float near, OcclusionProjection mode) {
  if (!(near > 0.0f) || !std::isfinite(near)) return RasterStatus::bad_argument;
  near_ = near, mode_ = mode;
  stats_ = {};
  // Every tile clean (empty, its farthest pixel at 0): pixels are written when first drawn.
  std::fill(tile_min_.begin(), tile_min_.end(), 0.0f);
  std::fill(tile_dirty_.begin(), tile_dirty_.end(), std::uint8_t{0});
  return RasterStatus::ok;
}

void OcclusionBuffer::clear_tile(std::size_t tile) noexcept {
  // In-screen pixels empty (0), those of edge tiles beyond the requested size +inf (queries
  // never read them directly); the span-fill kernels clear with the same function.
  static_assert(tile_size == 8 && tile_pixels == 64, "clear_tile_pixels() writes 8 x 8 tiles");
  const int tx = static_cast<int>(tile % static_cast<std::size_t>(tiles_x_));
  const int ty = static_cast<int>(tile / static_cast<std::size_t>(tiles_x_));
  detail::clear_tile_pixels(inverse_depth_.data() + tile * tile_pixels, tx, ty, width_, height_);
  tile_dirty_[tile] = 1;
}

const glm::vec4& OcclusionBuffer::transformed(std::span<const glm::vec3> positions, std::uint32_t i) {
  if (stamp_[i] != draw_stamp_) {
    // In double (the products of float entries are exact) and rounded once, so that every clip
    // coordinate lies within clip_relative_error of the exact m * p whatever cancels in the sums
    // (large world coordinates near the camera); the setup's margins cover that error.
    const glm::dvec4 exact = draw_matrix_ * glm::dvec4(glm::dvec3(positions[i]), 1.0);
    clip_[i] = encode_occlusion_clip(glm::vec4(exact), mode_);
    stamp_[i] = draw_stamp_;
  }
  return clip_[i];
}

RasterStatus OcclusionBuffer::draw(const glm::mat4& m, std::span<const glm::vec3> positions,
                                   std::span<const std::uint32_t> indices,
                                   std::span<const std::uint32_t> opposite, OccluderCoverage coverage) {
  if (indices.size() % 3 != 0 || (!opposite.empty() && opposite.size() != indices.size())) {
    return RasterStatus::bad_index;
  }
  for (int c = 0; c < 4; ++c) {
    if (!finite4(m[c])) return RasterStatus::non_finite_input;
  }
  // Vertices are transformed on first use in this draw (a cluster references a few of its
  // primitive's vertices): a stamp per vertex says whether clip_ holds it already.
  reserve_vertices(positions.size());
  // Converted once per draw rather than per vertex.
  draw_matrix_ = glm::dmat4(m);
  if (++draw_stamp_ == 0) {
    std::fill(stamp_.begin(), stamp_.end(), 0u);
    std::fill(union_screen_stamp_.begin(), union_screen_stamp_.end(), 0u);
    draw_stamp_ = 1;
  }
  const std::size_t n = positions.size();
  // Union coverage first: where it applies (small triangles), the per-triangle rules would
  // cover next to nothing at several times its cost.
  if (coverage != OccluderCoverage::triangles_only && !opposite.empty() &&
      draw_union(positions, indices, opposite, coverage == OccluderCoverage::union_only) &&
      coverage == OccluderCoverage::automatic) {
    return RasterStatus::ok;
  }
  if (coverage == OccluderCoverage::union_only) return RasterStatus::ok;
  for (std::size_t t = 0; t < indices.size(); t += 3) {
    const std::uint32_t i0 = indices[t], i1 = indices[t + 1], i2 = indices[t + 2];
    if (i0 >= n || i1 >= n || i2 >= n) {
      ++stats_.triangles;
      ++stats_.rejected;
      continue;
    }
    const glm::vec4 v[3] = {transformed(positions, i0), transformed(positions, i1),
                            transformed(positions, i2)};
    glm::vec4 o[3];
    bool has[3] = {false, false, false};
    if (!opposite.empty()) {
      for (int e = 0; e < 3; ++e) {
        const std::uint32_t k = opposite[t + static_cast<std::size_t>(e)] & ~opposite_inconsistent;
        if (k < n) o[e] = transformed(positions, k), has[e] = true;
      }
    }
    draw_triangle(v, o, has, clip_relative_error);
  }
  return RasterStatus::ok;
}

RasterStatus OcclusionBuffer::draw_clip(std::span<const glm::vec4> clip) {
  if (clip.size() % 3 != 0) return RasterStatus::bad_index;
  if (mode_ == OcclusionProjection::perspective) {
    draw_spans(clip);
    return RasterStatus::ok;
  }
  const bool none[3] = {false, false, false};
  std::size_t t = 0;
  // Batches of eight go through the float prefilter first (not at SimdLevel::scalar, the
  // reference): it only drops triangles that draw_triangle would reject, so the result is the
  // same, at a fraction of the cost for triangles too small to cover a pixel square.
  if (simd_ != SimdLevel::scalar) {
    constexpr int lanes = detail::occlusion_prefilter_lanes;
    // The reference's tightened near plane, rounded up to float.
    const double near = static_cast<double>(near_) * (1.0 + 1e-6);
    float near_w = static_cast<float>(near);
    if (static_cast<double>(near_w) < near) near_w = std::nextafter(near_w, inf);
    const detail::OcclusionPrefilterParams params{0.5f * static_cast<float>(width_),
                                                  0.5f * static_cast<float>(height_), near_w};
    const bool avx2 = simd_ == SimdLevel::avx2 || simd_ == SimdLevel::avx512;
    // Perspective clip coordinates are the caller's, exact; the orthographic encoding rounds.
    const double relative_error = mode_ == OcclusionProjection::perspective ? 0.0 : clip_relative_error;
    for (; t + 3 * lanes <= clip.size(); t += 3 * lanes) {
      glm::vec4 encoded[3 * lanes];
      const glm::vec4* v = clip.data() + t;  // perspective: the clip vertices themselves
      if (mode_ != OcclusionProjection::perspective) {
        for (int k = 0; k < 3 * lanes; ++k) encoded[k] = encode_occlusion_clip(v[k], mode_);
        v = encoded;
      }
      const std::uint32_t needed =
          avx2 ? detail::occlusion_prefilter_avx2(v, params) : detail::occlusion_prefilter(v, params);
      for (int l = 0; l < lanes; ++l) {
        if ((needed >> l) & 1u) {
          draw_triangle(v + 3 * l, v + 3 * l, none, relative_error);
        } else {
          ++stats_.triangles;
          ++stats_.rejected;
        }
      }
    }
  }
  for (; t < clip.size(); t += 3) {
    const glm::vec4 v[3] = {encode_occlusion_clip(clip[t], mode_), encode_occlusion_clip(clip[t + 1], mode_),
                            encode_occlusion_clip(clip[t + 2], mode_)};
    // Perspective clip coordinates are the caller's, exact; the orthographic encoding rounds.
    draw_triangle(v, v, none, mode_ == OcclusionProjection::perspective ? 0.0 : clip_relative_error);
  }
  return RasterStatus::ok;
}

void OcclusionBuffer::draw_triangle(const glm::vec4* v, const glm::vec4* opp, const bool* has_opp,
                                    double relative_error) {
  ++stats_.triangles;
  if (!finite4(v[0]) || !finite4(v[1]) || !finite4(v[2])) {
    ++stats_.rejected;
    return;
  }
  const double W = width_, H = height_;
  const double extent_x = tiles_x_ * tile_size, extent_y = tiles_y_ * tile_size;
  // The near plane, tightened so that rounding never admits a point in front of it.
  const double near = static_cast<double>(near_) * (1.0 + 1e-6);
  const H3 p[3] = {{v[0].x, v[0].y, v[0].w}, {v[1].x, v[1].y, v[1].w}, {v[2].x, v[2].y, v[2].w}};
  double max_w = 0.0;
  int in_front = 0;
  for (const H3& q : p) {
    if (q.w >= near) {
      max_w = std::max(max_w, q.w);
    } else {
      ++in_front;
    }
  }
  if (in_front == 3) {
    ++stats_.rejected;
    return;
  }
  // Coverage slack, pixels. The drawn clip coordinates may each lie within a relative
  // `relative_error` of the exact ones (transformed() rounds the double product once). A point of
  // the triangle with clip barycentrics l then sits, on screen, within
  //   W/2 r (sum l_i |x_i| + |x/w| sum l_i w_i) / w  (+ the same in y)
  // of the exact triangle's point with the same l, whose 1/w differs by a factor within 1 +- r
  // (the occludee test's relative margin covers that). Beyond the near plane that is at most
  // 2 r W/2 max |x_i / w_i| (x/w is a convex combination of the x_i / w_i); for a triangle reaching
  // in front of it, w >= near and |x/w| <= 2 over the buffer bound it. Squares widened by the
  // slack on every side then hold for the exact triangle too: a map moving no point farther than
  // the slack carries the widened square's image over the square itself.
  // The largest |x/w| and |y/w| of the vertices beyond the near plane (per axis: the slack is
  // their sum, not the largest per-vertex sum), and the slack they give.
  double most_x = 0.0, most_y = 0.0;
  const auto widen = [](const glm::vec4& c, double& mx, double& my) {
    mx = std::max(mx, std::fabs(static_cast<double>(c.x) / c.w));
    my = std::max(my, std::fabs(static_cast<double>(c.y) / c.w));
  };
  const auto slack_of = [&](double mx, double my) {
    return relative_error > 0.0 ? 2.0 * relative_error * (mx * 0.5 * W + my * 0.5 * H) * 1.01 + 1e-7 : 0.0;
  };
  // Pixel bounding box of the triangle's screen projection (only when it lies wholly beyond the
  // near plane, where the projection is finite and the triangle is its own clipped region).
  int bx0 = 0, by0 = 0, bx1 = -1, by1 = -1;
  if (in_front == 0) {
    // A pixel square can only count as covered when it fits inside this triangle and its
    // neighbours (each neighbour's own draw still sees this one). Two necessary conditions,
    // checked on the screen projection, skip triangles that could cover nothing:
    //  * the union is at least a pixel wide in x and in y, and has an area of at least 1;
    //  * without neighbours, the triangle alone encloses a unit square: its area is at least 2
    //    (the smallest triangle around a unit square has area 2) and its smallest height at
    //    least 1.
    double sx[3], sy[3];
    const auto project = [&](const glm::vec4& c, double& x, double& y) {
      x = (static_cast<double>(c.x) / c.w + 1.0) * 0.5 * W;
      y = (1.0 - static_cast<double>(c.y) / c.w) * 0.5 * H;
    };
    for (int k = 0; k < 3; ++k) project(v[k], sx[k], sy[k]);
    // The pixels the triangle's own projection touches, one pixel of margin for rounding; none
    // (a quarter of a clustered mesh's triangles, off the screen) is a rejection, as is covering
    // nothing below: testing it first gives the same result and counters for less.
    const double txmin = std::min({sx[0], sx[1], sx[2]}), txmax = std::max({sx[0], sx[1], sx[2]});
    const double tymin = std::min({sy[0], sy[1], sy[2]}), tymax = std::max({sy[0], sy[1], sy[2]});
    bx0 = floor_small(std::clamp(txmin, -2.0, W + 2.0)) - 1;
    by0 = floor_small(std::clamp(tymin, -2.0, H + 2.0)) - 1;
    bx1 = ceil_small(std::clamp(txmax, -2.0, W + 2.0));
    by1 = ceil_small(std::clamp(tymax, -2.0, H + 2.0));
    bx0 = std::max(bx0, 0), by0 = std::max(by0, 0);
    bx1 = std::min(bx1, width_ - 1), by1 = std::min(by1, height_ - 1);
    if (bx0 > bx1 || by0 > by1) {
      ++stats_.rejected;
      return;
    }
    const auto twice_area = [](double ax, double ay, double bx, double by, double cx, double cy) {
      return std::fabs((bx - ax) * (cy - ay) - (by - ay) * (cx - ax));
    };
    double xmin = txmin, xmax = txmax, ymin = tymin, ymax = tymax;
    const double triangle_area2 = twice_area(sx[0], sy[0], sx[1], sy[1], sx[2], sy[2]);
    double union_area2 = triangle_area2;
    bool any_neighbour = false;
    for (int e = 0; e < 3; ++e) {
      if (!has_opp[e] || !finite4(opp[e]) || !(opp[e].w >= near)) continue;
      double ox, oy;
      project(opp[e], ox, oy);
      xmin = std::min(xmin, ox), xmax = std::max(xmax, ox), ymin = std::min(ymin, oy),
      ymax = std::max(ymax, oy);
      const int b = (e + 1) % 3;
      union_area2 += twice_area(sx[e], sy[e], sx[b], sy[b], ox, oy);
      any_neighbour = true;
    }
    bool covers_nothing = xmax - xmin < 1.0 || ymax - ymin < 1.0 || union_area2 < 2.0;
    if (!any_neighbour && !covers_nothing) {
      double longest2 = 0.0;
      for (int k = 0; k < 3; ++k) {
        const double dx = sx[(k + 1) % 3] - sx[k], dy = sy[(k + 1) % 3] - sy[k];
        longest2 = std::max(longest2, dx * dx + dy * dy);
      }
      // Smallest height = twice the area / longest side.
      covers_nothing = triangle_area2 < 4.0 || triangle_area2 * triangle_area2 < longest2;
    }
    if (covers_nothing) {
      ++stats_.rejected;
      return;
    }
    // Hidden already (front to back, most late occluders are): what this draw stores in a pixel
    // is at most the largest inverse depth of the triangle or the neighbour it relied on there
    // (inverse depth is affine over each, so that is 1 / its nearest vertex's depth; the margins
    // only lower it). When every tile of the box holds at least that at its farthest pixel, no
    // pixel can change: skip the setup (the same result, at the cost of a few compares).
    if (hidden_behind(bx0, by0, bx1, by1, nearest_vertex_w(v, opp, has_opp, near))) {
      ++stats_.hidden;
      return;
    }
  }
  double slack = 0.0;
  if (in_front == 0) {
    for (int k = 0; k < 3; ++k) widen(v[k], most_x, most_y);
    slack = slack_of(most_x, most_y);
  } else if (relative_error > 0.0) {
    double ax = 0.0, ay = 0.0, aw = 0.0;
    for (const H3& q : p) {
      ax = std::max(ax, std::fabs(q.x)), ay = std::max(ay, std::fabs(q.y)), aw = std::max(aw, std::fabs(q.w));
    }
    slack =
        1.01 * relative_error * ((ax + 2.0 * aw) * 0.5 * W + (ay + 2.0 * aw) * 0.5 * H) / near * 1.01 + 1e-7;
  }
  PlaneSetup plane;
  // The edge lines, line[k] opposite vertex k: the plane's, the edges' and the neighbours' setup
  // share them.
  const H3 line[3] = {cross(p[1], p[2]), cross(p[2], p[0]), cross(p[0], p[1])};
  if (!make_plane(p[0], p[1], p[2], line[0], line[1], line[2], W, H, extent_x, extent_y, plane)) {
    ++stats_.rejected;
    return;
  }
  // The part beyond the near plane is bounded: its farthest point is a vertex beyond it, or on it.
  const double floor = 1.0 / std::max(max_w, near);
  const double sign = plane.det > 0.0 ? 1.0 : -1.0;
  // A screen point p is covered when every barycentric numerator sign * l_k . p is >= 0 (then
  // inverse depth, their sum over det, is >= 0 too) and, for a triangle reaching before the near
  // plane, when its inverse depth is at most 1 / near: no clipped vertex is ever computed.
  PixelLine lines[4];
  int n = 0;
  int edge_of_vertex[3];
  for (int k = 0; k < 3; ++k) {
    const H3& l = line[k];
    PixelLine e = to_pixels({sign * l.x, sign * l.y, sign * l.w}, W, H);
    if (!(std::fabs(e.a) + std::fabs(e.b) > 1e-300 * std::fabs(e.c))) {
      edge_of_vertex[k] = -1;  // a line at infinity: a constant sign over the screen
      if (!(e.c > 0.0)) {
        ++stats_.rejected;
        return;
      }
      continue;
    }
    edge_of_vertex[k] = n;
    lines[n++] = e;
  }
  if (in_front > 0) {
    ++stats_.clipped;
    lines[n++] = {-plane.f.a, -plane.f.b, 1.0 / near - plane.f.c};
  }
  int px0 = bx0, py0 = by0, px1 = bx1, py1 = by1;
  if (in_front > 0 && !region_bounds(lines, n, W, H, px0, py0, px1, py1)) {
    ++stats_.rejected;
    return;
  }
  OcclusionTriangle tri;
  tri.edge_count = n;
  EdgeSetup edges[4];
  for (int i = 0; i < n; ++i) {
    edges[i] = make_edge(lines[i], extent_x, extent_y, slack);
    if (i == n - 1 && in_front > 0) {
      // The near edge's coefficients carry the plane's rounding too.
      const double s = std::fabs(lines[i].a) + std::fabs(lines[i].b);
      edges[i].c_in -= plane.error / s;
      edges[i].c_out += plane.error / s;
    }
    tri.edge[i] = to_float(edges[i]);
    tri.neighbour_of_edge[i] = -1;
  }
  tri.plane = to_float_plane(plane, floor, 1.0 / near, extent_x, extent_y, slack);
  // Neighbours across the edges of a triangle wholly beyond the near plane: input edge e joins
  // vertices e and e + 1, the edge opposite vertex (e + 2) % 3. A kernel reads edge i's
  // neighbour only in tiles where edge i is active, so each is set up when the first such tile
  // is rasterised (a fifth of them never are: their tiles are wholly inside the edge, rejected or
  // nearer already); the same computation whenever it runs, so the same bits.
  int input_edge_of[4] = {-1, -1, -1, -1};
  std::uint32_t pending = 0;  // line indices whose neighbour is not set up yet
  if (in_front == 0) {
    for (int e = 0; e < 3; ++e) {
      const int i = edge_of_vertex[(e + 2) % 3];
      if (!has_opp[e] || i < 0) continue;
      input_edge_of[i] = e;
      pending |= 1u << i;
    }
  }
  int neighbours = 0;
  const auto set_up_neighbour = [&](int i) {
    const int e = input_edge_of[i];
    const int k = (e + 2) % 3;
    const glm::vec4& oc = opp[e];
    if (!finite4(oc) || !(oc.w >= near)) return;
    const H3 o{oc.x, oc.y, oc.w};
    const H3& a = p[e];
    const H3& b = p[(e + 1) % 3];
    // The neighbour must lie strictly on the other side of the shared edge on screen (all w > 0,
    // so the sign of l . o is the side of o's projection).
    const H3& l = line[k];
    if (!(sign * dot(l, o) < -1e-9 * abs_dot(l, o))) return;
    PlaneSetup nplane;
    if (!make_plane(a, b, o, cross(b, o), cross(o, a), line[k], W, H, extent_x, extent_y, nplane)) return;
    // Its other two edges, oriented towards its interior (b for the edge a-o, a for o-b).
    const H3 la = cross(a, o), lb = cross(o, b);
    const double sa = dot(la, b) > 0.0 ? 1.0 : -1.0, sb = dot(lb, a) > 0.0 ? 1.0 : -1.0;
    const PixelLine fa = to_pixels({sa * la.x, sa * la.y, sa * la.w}, W, H);
    const PixelLine fb = to_pixels({sb * lb.x, sb * lb.y, sb * lb.w}, W, H);
    if (!(std::fabs(fa.a) + std::fabs(fa.b) > 0.0) || !(std::fabs(fb.a) + std::fabs(fb.b) > 0.0)) return;
    detail::OcclusionNeighbour& nbr = tri.neighbour[neighbours];
    double nx = most_x, ny = most_y;
    widen(oc, nx, ny);
    const double nslack = slack_of(nx, ny);
    nbr.f1 = to_float(make_edge(fa, extent_x, extent_y, nslack));
    nbr.f2 = to_float(make_edge(fb, extent_x, extent_y, nslack));
    nbr.plane =
        to_float_plane(nplane, 1.0 / std::max({a.w, b.w, o.w}), 1.0 / near, extent_x, extent_y, nslack);
    tri.neighbour_of_edge[i] = static_cast<std::int8_t>(neighbours++);
  };
  const detail::OcclusionTileKernel kernel = pick_kernel(simd_);
  // An upper bound of what the kernels compute from the float plane over a tile (their float
  // evaluation error included; neighbours' planes only lower it): a tile whose farthest pixel is
  // already at least that near cannot change, so it is skipped (the result is the same).
  const double plane_p = tri.plane.p, plane_q = tri.plane.q, plane_r = tri.plane.r;
  const double plane_slack =
      error_factor * float_eps *
      (std::fabs(plane_p) * extent_x + std::fabs(plane_q) * extent_y + std::fabs(plane_r));
  const int tx0 = px0 / tile_size, tx1 = px1 / tile_size, ty0 = py0 / tile_size, ty1 = py1 / tile_size;
  // Per edge, its best and worst value over a tile as an offset from its value at the tile's
  // top-left pixel: the corners that maximise and minimise a px + b py.
  constexpr double last = tile_size - 1;
  double best_offset[4], worst_offset[4];
  for (int i = 0; i < n; ++i) {
    const EdgeSetup& e = edges[i];
    best_offset[i] = std::max(e.a, 0.0) * last + std::max(e.b, 0.0) * last + e.c_out;
    worst_offset[i] = std::min(e.a, 0.0) * last + std::min(e.b, 0.0) * last + e.c_in;
  }
  const double plane_offset =
      std::max(plane_p, 0.0) * last + std::max(plane_q, 0.0) * last + plane_r + plane_slack;
  for (int ty = ty0; ty <= ty1; ++ty) {
    const double y_lo = ty * tile_size;
    // The span of tiles of this row that no edge rejects outright. Edge i rejects tile tx when
    // value(tx) = (a 8 tx + b y) + best offset < 0, computed exactly as the classification below
    // does; rounding is monotone, so value(tx) is monotone in tx like the exact value and the
    // tiles an edge keeps are a prefix or a suffix of the row. A guess from the solved equation
    // is moved to that boundary by evaluating value() itself (a step or two), so the span holds
    // exactly the tiles the classification keeps: none is visited only to be rejected.
    int span0 = tx0, span1 = tx1;
    for (int i = 0; i < n && span0 <= span1; ++i) {
      const double a = edges[i].a, b_y = edges[i].b * y_lo, offset = best_offset[i];
      const auto rejects = [&](int tx) {
        const double at = a * static_cast<double>(tx * tile_size) + b_y;
        return at + offset < 0.0;
      };
      const double slope = a * tile_size, at_zero = b_y + offset;
      if (slope > 0.0) {
        int g = std::clamp(floor_small(std::clamp(-at_zero / slope, -1.0, tiles_x_ + 1.0)), span0, span1 + 1);
        while (g > span0 && !rejects(g - 1)) --g;
        while (g <= span1 && rejects(g)) ++g;
        span0 = g;
      } else if (slope < 0.0) {
        int g = std::clamp(ceil_small(std::clamp(-at_zero / slope, -1.0, tiles_x_ + 1.0)), span0 - 1, span1);
        while (g < span1 && !rejects(g + 1)) ++g;
        while (g >= span0 && rejects(g)) --g;
        span1 = g;
      } else if (rejects(span0)) {
        span1 = span0 - 1;
      }
    }
    for (int tx = span0; tx <= span1; ++tx) {
      const double x_lo = tx * tile_size;
      // Nearer already first (the cheaper test; both only skip the tile).
      const std::size_t t =
          static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles_x_) + static_cast<std::size_t>(tx);
      const double nearest_inv =
          std::max(plane_p * x_lo + plane_q * y_lo + plane_offset, static_cast<double>(tri.plane.floor));
      if (nearest_inv <= static_cast<double>(tile_min_[t])) continue;
      std::uint32_t active = 0, rejected = 0;
      for (int i = 0; i < n; ++i) {
        const double at = edges[i].a * x_lo + edges[i].b * y_lo;
        // Every pixel square of the tile lies outside this edge: the triangle touches none of
        // them (a neighbour that covers them draws them itself). The span above holds no such
        // tile unless the values are NaN; kept as the rule itself.
        rejected |= static_cast<std::uint32_t>(at + best_offset[i] < 0.0);
        active |= static_cast<std::uint32_t>(!(at + worst_offset[i] >= 0.0)) << i;
      }
      if (rejected != 0) continue;
      // The neighbours of the edges this tile tests, first use only.
      for (std::uint32_t todo = active & pending; todo != 0; todo &= todo - 1) {
        set_up_neighbour(std::countr_zero(todo));
      }
      pending &= ~active;
      touch_tile(t);
      tile_min_[t] =
          kernel(tri, active, tx * tile_size, ty * tile_size, inverse_depth_.data() + t * tile_pixels);
      ++stats_.tiles_touched;
    }
  }
}

bool OcclusionBuffer::hidden_behind(int px0, int py0, int px1, int py1, double nearest_w) const noexcept {
  if (!(nearest_w > 0.0)) return false;
  // 1 / nearest_w rounded up to float, with room for the rounding of the division.
  const double bound = (1.0 / nearest_w) * (1.0 + 1e-6);
  float bound_f = static_cast<float>(bound);
  if (static_cast<double>(bound_f) < bound) bound_f = detail::next_float_up(bound_f);
  for (int ty = py0 / tile_size; ty <= py1 / tile_size; ++ty) {
    for (int tx = px0 / tile_size; tx <= px1 / tile_size; ++tx) {
      const std::size_t t =
          static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles_x_) + static_cast<std::size_t>(tx);
      if (!(tile_min_[t] >= bound_f)) return false;  // a clean tile's minimum is 0
    }
  }
  return true;
}

bool OcclusionBuffer::rect_visible(const OcclusionRect& rect, float nearest) const noexcept {
  return count_visible_pixels(rect, nearest, 1) > 0;
}

namespace {

// The part of `rect` (clamped to the width x height buffer) in each tile that the tile's minimum
// does not prove hidden at `threshold`, tiles in row order: calls f(t, xa, xb, ya, yb) with the
// part's tile-local bounds until it returns true, and returns whether it did.
template <class F>
bool for_open_tiles(const OcclusionRect& rect, int width, int height, int tiles_x,
                    const std::vector<float>& tile_min, float threshold, F&& f) {
  constexpr int ts = OcclusionBuffer::tile_size;
  const int x0 = std::max(rect.x0, 0), y0 = std::max(rect.y0, 0);
  const int x1 = std::min(rect.x1, width - 1), y1 = std::min(rect.y1, height - 1);
  for (int ty = y0 / ts; ty <= y1 / ts && y0 <= y1; ++ty) {
    for (int tx = x0 / ts; tx <= x1 / ts && x0 <= x1; ++tx) {
      const std::size_t t =
          static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles_x) + static_cast<std::size_t>(tx);
      if (tile_min[t] > threshold) continue;
      const int ya = std::max(y0 - ty * ts, 0), yb = std::min(y1 - ty * ts, ts - 1);
      const int xa = std::max(x0 - tx * ts, 0), xb = std::min(x1 - tx * ts, ts - 1);
      if (f(t, xa, xb, ya, yb)) return true;
    }
  }
  return false;
}

}  // namespace

std::uint32_t OcclusionBuffer::count_visible_pixels(const OcclusionRect& rect, float nearest,
                                                    std::uint32_t limit) const noexcept {
  if (limit == 0) return 0;
  if (std::max(rect.x0, 0) > std::min(rect.x1, width_ - 1) ||
      std::max(rect.y0, 0) > std::min(rect.y1, height_ - 1))
    return 0;
  // Hidden at a pixel when its stored inverse depth exceeds the occludee's by the margin.
  if (!(nearest > 0.0f)) return limit;
  const float threshold = occludee_threshold(nearest);
  std::uint32_t open = 0;
  (void)for_open_tiles(
      rect, width_, height_, tiles_x_, tile_min_, threshold,
      [&](std::size_t t, int xa, int xb, int ya, int yb) {
        if (tile_dirty_[t] == 0) {  // clean: every pixel of it is empty
          open += static_cast<std::uint32_t>((yb - ya + 1) * (xb - xa + 1));
          return open >= limit;
        }
        const float* p = inverse_depth_.data() + t * tile_pixels;
#if defined(__SSE2__)
        // A row of the tile as two 4-lane compares, the columns outside [xa, xb] masked off: the
        // same count as the loop below (!(v > threshold) is open, NaN included).
        static_assert(tile_size == 8);
        const __m128 th = _mm_set1_ps(threshold);
        const unsigned columns = (0xffu >> (7 - (xb - xa))) << xa;
        for (int y = ya; y <= yb; ++y) {
          const float* row = p + y * tile_size;
          const unsigned m = static_cast<unsigned>(_mm_movemask_ps(_mm_cmpngt_ps(_mm_loadu_ps(row), th))) |
                             static_cast<unsigned>(_mm_movemask_ps(_mm_cmpngt_ps(_mm_loadu_ps(row + 4), th)))
                                 << 4;
          // Bits set in a byte from two nibbles (std::popcount is a library call on baseline x86-64).
          constexpr std::uint8_t nibble_bits[16] = {0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4};
          const unsigned bits = m & columns;
          open += static_cast<std::uint32_t>(nibble_bits[bits & 15u] + nibble_bits[bits >> 4]);
          if (open >= limit) return true;
        }
#else
        for (int y = ya; y <= yb; ++y) {
          for (int x = xa; x <= xb; ++x) {
            if (!(p[y * tile_size + x] > threshold) && ++open >= limit) return true;
          }
        }
#endif
        return false;
      });
  return std::min(open, limit);
}

bool OcclusionBuffer::find_visible_pixel(const OcclusionRect& rect, float nearest, int& x,
                                         int& y) const noexcept {
  x = std::max(rect.x0, 0), y = std::max(rect.y0, 0);
  if (x > std::min(rect.x1, width_ - 1) || y > std::min(rect.y1, height_ - 1)) return false;
  if (!(nearest > 0.0f)) return true;
  const float threshold = occludee_threshold(nearest);
  return for_open_tiles(rect, width_, height_, tiles_x_, tile_min_, threshold,
                        [&](std::size_t t, int xa, int xb, int ya, int yb) {
                          const float* p = inverse_depth_.data() + t * tile_pixels;
                          const int tx = static_cast<int>(t % static_cast<std::size_t>(tiles_x_)),
                                    ty = static_cast<int>(t / static_cast<std::size_t>(tiles_x_));
                          for (int py = ya; py <= yb; ++py) {
                            for (int px = xa; px <= xb; ++px) {
                              if (tile_dirty_[t] == 0 || !(p[py * tile_size + px] > threshold)) {
                                x = tx * tile_size + px, y = ty * tile_size + py;
                                return true;
                              }
                            }
                          }
                          return false;
                        });
}

bool OcclusionBuffer::box_visible(const glm::mat4& clip_from_world, const Aabb& box) const noexcept {
  const ProjectedBox pb = project_box(clip_from_world, box, near_, width_, height_, mode_);
  if (pb.crosses_near) return true;
  if (pb.offscreen) return false;
  return rect_visible(pb.rect, pb.nearest);
}

float OcclusionBuffer::depth_at(int x, int y) const noexcept {
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return inf;
  const std::size_t t = static_cast<std::size_t>(y / tile_size) * static_cast<std::size_t>(tiles_x_) +
                        static_cast<std::size_t>(x / tile_size);
  if (tile_dirty_[t] == 0) return inf;
  const float iw =
      inverse_depth_[t * tile_pixels + static_cast<std::size_t>((y % tile_size) * tile_size + x % tile_size)];
  return iw > 0.0f ? 1.0f / iw : inf;
}

bool OcclusionBuffer::read_depth(std::span<float> out) const noexcept {
  return detail::read_depth_rows(*this, out);
}

std::size_t OcclusionBuffer::capacity_bytes() const noexcept {
  return inverse_depth_.capacity() * sizeof(float) + tile_min_.capacity() * sizeof(float) +
         tile_dirty_.capacity() + clip_.capacity() * sizeof(glm::vec4) +
         stamp_.capacity() * sizeof(std::uint32_t) + union_winding_.capacity() * sizeof(std::int32_t) +
         union_dirty_.capacity() + union_bound_.capacity() * sizeof(float) +
         union_screen_.capacity() * sizeof(glm::dvec2) +
         union_screen_stamp_.capacity() * sizeof(std::uint32_t) + union_side_.capacity();
}

}  // namespace cullkit
