// Occludee test on a mesh's own triangles: OcclusionBuffer::triangles_visible(). A cluster's
// oriented box still reaches past its triangles (a patch bent around a corner, a strip along a
// wall's foot), and its nearest corner lies in front of most of them; each triangle tested on the
// pixels its projection touches, row by row at the row's own nearest depth, proves more clusters
// hidden.
//
// Float placement: an engine (or the Embree oracle) places a vertex with a float transform, which
// rounds each coordinate by less than pad = 2^-18 (the magnitudes involved) (parallelepiped.cpp
// explains the bound). A world displacement d with |d_i| <= pad moves clip x by at most
// pad |row_x|_1 and w by at most pad |row_w|_1 =: dw, so x / w by at most
// (pad |row_x|_1 + |x / w| dw) / (w - dw): the float-placed triangle projects into the double one
// widened by the largest such screen pad of its vertices, at a depth of at least min_i (w_i - dw_i).
#include <cullkit/raster/occlusion_buffer.hpp>

#include "occlusion_row_span.hpp"
#include "occlusion_setup_math.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace cullkit {
namespace {

// See parallelepiped.cpp: 64 float ulps of the magnitudes a float affine transform rounds against.
constexpr double relative_pad = 1.0 / 262144.0;

// Largest 1/w over a screen segment clipped to the band b0 <= y <= b1, its ends at screen
// heights ay and by with inverse depths ia and ib; 0 when it misses the band. 1/w is affine in
// screen space over a triangle, so along the segment it is the lerp of the ends' at the screen
// parameter (the same in x and y). Raised by 1e-12 of the larger end's for the rounding of the
// parameter and the lerp.
double max_inverse_depth_in_band(double ay, double ia, double by, double ib, double b0, double b1) noexcept {
  if (ay > by) std::swap(ay, by), std::swap(ia, ib);
  if (by < b0 || ay > b1) return 0.0;
  const double pad = 1e-12 * std::max(ia, ib);
  if (!(by - ay > 0.0)) return std::max(ia, ib) + pad;
  const double t0 = (std::max(ay, b0) - ay) / (by - ay), t1 = (std::min(by, b1) - ay) / (by - ay);
  return std::max(ia + (ib - ia) * t0, ia + (ib - ia) * t1) + pad;
}

}  // namespace

bool OcclusionBuffer::triangles_visible(const glm::mat4& clip_from_world, const glm::mat4& world_from_model,
                                        std::span<const glm::vec3> positions,
                                        std::span<const std::uint32_t> indices,
                                        bool skip_back_faces) const noexcept {
  if (mode_ != OcclusionProjection::perspective || width_ <= 0 || height_ <= 0) return true;
  const glm::dmat4 vp(clip_from_world), wm(world_from_model);
  // Column-major: vp[col][row]. The 1-norms of the x, y and w rows over world x, y, z.
  const auto row_norm = [&](int row) {
    return std::fabs(vp[0][row]) + std::fabs(vp[1][row]) + std::fabs(vp[2][row]);
  };
  const double nx = row_norm(0), ny = row_norm(1), nw = row_norm(3);
  const double map_norm = std::max(
      {glm::length(glm::dvec3(wm[0])), glm::length(glm::dvec3(wm[1])), glm::length(glm::dvec3(wm[2]))});
  const double half_w = 0.5 * width_, half_h = 0.5 * height_;
  const double near = static_cast<double>(near_);
  // Projected vertices, cached by index (a cluster's triangles share most of their vertices):
  // direct-mapped, so each slot holds the last index that hashed to it.
  struct Projected {
    std::uint32_t index;
    bool ok;  // wholly beyond the near plane, finite
    double sx, sy, w_min, pad_x, pad_y;
    double dw;        // bound of the float placement's move of w (w_min = w - dw)
    glm::dvec3 clip;  // (x, y, w)
    double clip_pad;  // bound of the float placement's move of `clip` (2-norm)
  };
  constexpr std::uint32_t cache_size = 64;
  Projected cache[cache_size];
  for (Projected& e : cache) e.index = 0xffffffffu;
  const auto project = [&](std::uint32_t i) -> const Projected& {
    Projected& e = cache[i % cache_size];
    if (e.index == i) return e;
    e.index = i;
    const glm::dvec3 p(positions[i]);
    const glm::dvec3 world = glm::dvec3(wm * glm::dvec4(p, 1.0));
    const double local_mag = std::max({std::fabs(p.x), std::fabs(p.y), std::fabs(p.z)});
    const double world_mag = std::max({std::fabs(world.x), std::fabs(world.y), std::fabs(world.z)});
    const double pad = relative_pad * (world_mag + local_mag * map_norm);
    const glm::dvec4 c = vp * glm::dvec4(world, 1.0);
    const double dw = pad * nw;
    e.w_min = c.w - dw;
    e.dw = dw;
    // Not wholly beyond the near plane (NaN included): never hidden.
    e.ok = e.w_min > near && std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.w) &&
           std::isfinite(pad);
    if (!e.ok) return e;
    const double x = c.x / c.w, y = c.y / c.w;
    e.sx = (x + 1.0) * half_w, e.sy = (1.0 - y) * half_h;
    e.pad_x = half_w * (pad * nx + std::fabs(x) * dw) / e.w_min;
    e.pad_y = half_h * (pad * ny + std::fabs(y) * dw) / e.w_min;
    e.clip = glm::dvec3(c.x, c.y, c.w);
    e.clip_pad = pad * std::sqrt(nx * nx + ny * ny + nw * nw);
    return e;
  };
  // Back faces (skip_back_faces): the eye lies on a triangle's inner side when det[c0 c1 c2] of its
  // clip (x, y, w) vertices has the sign of det(world 3x3) det(clip (x, y, w) rows): the eye maps
  // to (0, 0, 0), so c_i = L (P_i - E), and det[P0 - E, P1 - E, P2 - E] = n . (P0 - E) for the
  // counter-clockwise normal n. Only a determinant beyond the float placement's reach counts.
  const auto at = [&](int row, int col) { return vp[col][row]; };
  const int rows[3] = {0, 1, 3};
  const double det_l = at(rows[0], 0) * (at(rows[1], 1) * at(rows[2], 2) - at(rows[1], 2) * at(rows[2], 1)) -
                       at(rows[0], 1) * (at(rows[1], 0) * at(rows[2], 2) - at(rows[1], 2) * at(rows[2], 0)) +
                       at(rows[0], 2) * (at(rows[1], 0) * at(rows[2], 1) - at(rows[1], 1) * at(rows[2], 0));
  const double det_w = glm::determinant(glm::dmat3(wm));
  const double back_sign = det_l * det_w > 0.0 ? 1.0 : (det_l * det_w < 0.0 ? -1.0 : 0.0);
  const auto clearly_back = [&](const Projected& a, const Projected& b, const Projected& c) {
    const glm::dvec3 bc = glm::cross(b.clip, c.clip), ca = glm::cross(c.clip, a.clip),
                     ab = glm::cross(a.clip, b.clip);
    const double d = glm::dot(a.clip, bc);
    const double e = std::max({a.clip_pad, b.clip_pad, c.clip_pad});
    const double mag = glm::length(a.clip) + glm::length(b.clip) + glm::length(c.clip);
    // First order: each vertex's move times the cross product of the other two; then the rest.
    const double bound = 2.0 * (a.clip_pad * glm::length(bc) + b.clip_pad * glm::length(ca) +
                                c.clip_pad * glm::length(ab) + 3.0 * e * e * mag + e * e * e) +
                         1e-12 * std::fabs(glm::dot(glm::abs(a.clip), glm::abs(bc)));
    return back_sign * d > bound;
  };
  bool on_screen = false;
  for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
    double sx[3], sy[3];
    double nearest = std::numeric_limits<double>::infinity(), pad_x = 0.0, pad_y = 0.0, dw_max = 0.0;
    double iw[3];
    Projected v[3];
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t i = indices[t + static_cast<std::size_t>(k)];
      if (i >= positions.size()) return true;
      v[k] = project(i);
      if (!v[k].ok) return true;
      sx[k] = v[k].sx, sy[k] = v[k].sy;
      pad_x = std::max(pad_x, v[k].pad_x), pad_y = std::max(pad_y, v[k].pad_y);
      nearest = std::min(nearest, v[k].w_min);
      dw_max = std::max(dw_max, v[k].dw);
      iw[k] = 1.0 / v[k].clip.z;
    }
    const double slack_x = pad_x + detail::span_slack, slack_y = pad_y + detail::span_slack;
    const double xmin = std::min({sx[0], sx[1], sx[2]}) - slack_x,
                 xmax = std::max({sx[0], sx[1], sx[2]}) + slack_x;
    const double ymin = std::min({sy[0], sy[1], sy[2]}) - slack_y,
                 ymax = std::max({sy[0], sy[1], sy[2]}) + slack_y;
    if (!std::isfinite(xmin + xmax + ymin + ymax)) return true;
    if (!(xmax >= 0.0 && ymax >= 0.0 && xmin < width_ && ymin < height_)) continue;  // off screen
    on_screen = true;
    if (skip_back_faces && clearly_back(v[0], v[1], v[2])) continue;
    const float near_f = detail::float_at_most(nearest);
    const OcclusionRect rect{std::max(detail::floor_clamped(xmin, 0, width_ - 1), 0),
                             std::max(detail::floor_clamped(ymin, 0, height_ - 1), 0),
                             std::min(detail::floor_clamped(xmax, 0, width_ - 1), width_ - 1),
                             std::min(detail::floor_clamped(ymax, 0, height_ - 1), height_ - 1)};
    if (!rect_visible(rect, near_f)) continue;
    // Row by row: the widened triangle (the triangle plus the pad box) meets the band [y, y + 1]
    // where the triangle meets the band widened by the y pad, in its x range there widened by the
    // x pad.
    for (int y = rect.y0; y <= rect.y1; ++y) {
      const double b0 = y - slack_y, b1 = y + 1 + slack_y;
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (int k = 0; k < 3; ++k)
        detail::add_segment_in_band(sx[k], sy[k], sx[(k + 1) % 3], sy[(k + 1) % 3], b0, b1, lo, hi);
      if (!(lo <= hi)) continue;
      const OcclusionRect row{std::max(detail::floor_clamped(lo - slack_x, 0, width_ - 1), rect.x0), y,
                              std::min(detail::floor_clamped(hi + slack_x, 0, width_ - 1), rect.x1), y};
      if (row.x0 > row.x1) continue;
      // The row's own nearest depth: a point of the float-placed triangle in this pixel row has the
      // clip barycentrics of a point of this one in the band, at a depth w of at most dw_max more;
      // over the band's part of the triangle, 1/w peaks at a vertex of that part (a vertex inside
      // the band or an edge's crossing of its border). On a floor or a wall seen at a slant, the
      // triangle's nearest vertex lies far in front of most of its rows.
      double iw_row = 0.0;
      for (int k = 0; k < 3; ++k) {
        const int j = (k + 1) % 3;
        iw_row = std::max(iw_row, max_inverse_depth_in_band(sy[k], iw[k], sy[j], iw[j], b0, b1));
      }
      const double row_nearest = iw_row > 0.0 ? std::max(nearest, 1.0 / iw_row - dw_max) : nearest;
      if (rect_visible(row, detail::float_at_most(row_nearest))) return true;
    }
  }
  // Hidden when some triangle reached the screen and every one that did is hidden; triangles all
  // off screen are the frustum's business, kept as rectangles off screen are.
  return !on_screen;
}

}  // namespace cullkit
