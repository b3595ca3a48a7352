// inner_box(): the largest box c + s (B - c) inside a closed mesh, by bisection on s.
//
// Why the result is inside: the winding number of a closed oriented surface is constant on any
// connected set the surface does not meet. The box is connected, no triangle meets it (the
// separating-axis test below runs on the box widened by a margin far above double rounding, so a
// reported separation is a real one), and its centre's winding number is non-zero, so every point
// of the box has a non-zero winding number: a ray from it to a point of winding number zero (an
// eye outside the mesh's bounding box) crosses the surface.
#include <cullkit/scene/inner_box.hpp>

#include "inner_solid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cullkit {
namespace {

struct DBox {
  glm::dvec3 c, h;  // centre, half extents (>= 0)
};

// Separating-axis test of triangle (a, b, c) against box `box` (Akenine-Moller 2001: the box's
// three face normals, the triangle's normal and the nine edge cross products). True when some
// axis separates them (strictly): then they do not meet.
bool separated(glm::dvec3 a, glm::dvec3 b, glm::dvec3 c, const DBox& box) {
  a -= box.c, b -= box.c, c -= box.c;
  const glm::dvec3 h = box.h;
  // Box face normals (the triangle's bounding box against the box).
  for (int i = 0; i < 3; ++i) {
    if (std::min({a[i], b[i], c[i]}) > h[i] || std::max({a[i], b[i], c[i]}) < -h[i]) return true;
  }
  const glm::dvec3 e[3] = {b - a, c - b, a - c};
  const auto axis_separates = [&](const glm::dvec3& n) {
    const double pa = glm::dot(n, a), pb = glm::dot(n, b), pc = glm::dot(n, c);
    const double r = h.x * std::abs(n.x) + h.y * std::abs(n.y) + h.z * std::abs(n.z);
    return std::min({pa, pb, pc}) > r || std::max({pa, pb, pc}) < -r;
  };
  if (axis_separates(glm::cross(e[0], e[1]))) return true;
  for (const glm::dvec3& edge : e) {
    for (int i = 0; i < 3; ++i) {
      glm::dvec3 unit(0.0);
      unit[i] = 1.0;
      if (axis_separates(glm::cross(unit, edge))) return true;
    }
  }
  return false;
}

}  // namespace

std::optional<Aabb> inner_box(std::span<const glm::vec3> positions, std::span<const std::uint32_t> indices) {
  const std::optional<detail::SolidExtent> extent = detail::solid_extent(positions, indices);
  if (!extent) return std::nullopt;
  const glm::dvec3 lo = extent->lo, hi = extent->hi, mean = extent->mean;
  const double margin = extent->margin;
  const std::size_t triangles = extent->indices.size() / 3;
  const auto corner = [&](std::size_t t, int k) {
    return glm::dvec3(positions[indices[3 * t + static_cast<std::size_t>(k)]]);
  };
  const auto clear_of_surface = [&](const DBox& box) {
    const DBox widened{box.c, box.h + margin};
    for (std::size_t t = 0; t < triangles; ++t) {
      if (!separated(corner(t, 0), corner(t, 1), corner(t, 2), widened)) return false;
    }
    return true;
  };

  std::optional<Aabb> best;
  double best_volume = 0.0;
  for (const glm::dvec3 centre : {(lo + hi) * 0.5, mean}) {
    // The largest s whose box c + s (B - c) is clear; B - c spans [lo - c, hi - c] per axis.
    const auto box_at = [&](double s) {
      const glm::dvec3 bmin = centre + s * (lo - centre), bmax = centre + s * (hi - centre);
      return DBox{(bmin + bmax) * 0.5, (bmax - bmin) * 0.5};
    };
    constexpr double min_s = 1.0 / 64.0;
    if (!clear_of_surface(box_at(min_s))) continue;
    // The centre lies off the surface by at least the small box: its winding number is an integer
    // to within far less than 0.5.
    if (!(std::abs(detail::winding_number(positions, extent->indices, centre)) >= 0.5)) continue;
    double ok = min_s, bad = 1.0;
    if (clear_of_surface(box_at(1.0))) ok = 1.0;
    for (int step = 0; step < 12 && ok < bad; ++step) {
      const double s = 0.5 * (ok + bad);
      (clear_of_surface(box_at(s)) ? ok : bad) = s;
    }
    const DBox box = box_at(ok);
    const glm::dvec3 dmin = box.c - box.h, dmax = box.c + box.h;
    // Inward to float: every float box point lies in the tested box.
    Aabb out;
    for (int i = 0; i < 3; ++i) {
      float fmin = static_cast<float>(dmin[i]), fmax = static_cast<float>(dmax[i]);
      if (static_cast<double>(fmin) < dmin[i])
        fmin = std::nextafter(fmin, std::numeric_limits<float>::infinity());
      if (static_cast<double>(fmax) > dmax[i])
        fmax = std::nextafter(fmax, -std::numeric_limits<float>::infinity());
      out.min[i] = fmin;
      out.max[i] = fmax;
    }
    if (out.empty()) continue;
    const glm::dvec3 size = glm::dvec3(out.max) - glm::dvec3(out.min);
    const double volume = size.x * size.y * size.z;
    if (volume > best_volume) best = out, best_volume = volume;
  }
  return best;
}

}  // namespace cullkit
