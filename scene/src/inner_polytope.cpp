// inner_polytope(): the largest box with cut corners, c + s H Q_t, inside a closed mesh.
//
// Q_t = {u : |u_i| <= 1, |u_x| + |u_y| + |u_z| <= 3 - t} is the unit cube with its corners cut at
// t along each edge; it is symmetric about 0, so on a world axis n the polytope spans
// n.c +- s k(n), with the support k(n) = |Hn|_1 - t min_i |(Hn)_i| (the largest of the vertices'
// projections, the permutations of (+-1, +-1, +-(1 - t))). A triangle whose projection on n lies
// beyond n.c + s k(n) + margin |n| (or below its negative) is separated from the polytope widened
// by a ball of radius `margin`, for this s and every smaller one: the axis's "separating scale" is
// (the distance of the triangle's interval from n.c, less the margin) / k(n). A triangle is clear
// of the polytope for every s below the largest separating scale over the axes, so the largest
// clear s is the minimum of that over the triangles; no bisection is needed.
//
// Why the result is inside: as for inner_box(), the winding number of a closed oriented surface
// is constant on any connected set the surface does not meet; the polytope is connected, no
// triangle meets it (a separating axis is a proof), and its centre's winding number is non-zero.
#include <cullkit/scene/inner_polytope.hpp>

#include "inner_solid.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <limits>

namespace cullkit {
namespace {

constexpr double corner_cuts[] = {0.0, 0.25, 0.5, 0.65, 0.8};
constexpr std::size_t cut_count = std::size(corner_cuts);
constexpr double min_scale = 1.0 / 64.0;

// The polytope's directions, world space: its face normals (the axes, and H^-1 times the four
// diagonals up to sign) and edge directions (the axes, and H times the six face diagonals).
struct PolytopeDirections {
  std::array<glm::dvec3, 7> faces;
  std::array<glm::dvec3, 9> edges;
};

PolytopeDirections directions(const glm::dvec3& h) {
  PolytopeDirections d;
  const glm::dvec3 inv = 1.0 / h;
  d.faces = {glm::dvec3(1, 0, 0),       glm::dvec3(0, 1, 0),        glm::dvec3(0, 0, 1),
             inv * glm::dvec3(1, 1, 1), inv * glm::dvec3(1, 1, -1), inv * glm::dvec3(1, -1, 1),
             inv * glm::dvec3(-1, 1, 1)};
  d.edges = {glm::dvec3(1, 0, 0),      glm::dvec3(0, 1, 0),      glm::dvec3(0, 0, 1),
             h * glm::dvec3(1, 1, 0),  h * glm::dvec3(1, -1, 0), h * glm::dvec3(1, 0, 1),
             h * glm::dvec3(1, 0, -1), h * glm::dvec3(0, 1, 1),  h * glm::dvec3(0, 1, -1)};
  return d;
}

// Lowers best[i] (the largest clear scale for corner_cuts[i] so far) to the largest scale at
// which the triangle (a, b, c), relative to the centre, is still separated from the polytope.
void lower_clear_scales(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& h,
                        const PolytopeDirections& dirs, double margin, std::array<double, cut_count>& best) {
  // sep[i]: the largest separating scale for cut i found so far on this triangle.
  std::array<double, cut_count> sep;
  sep.fill(-std::numeric_limits<double>::infinity());
  // True once no cut can be lowered by this triangle (an axis already separates it at best[i]).
  const auto settled = [&] {
    for (std::size_t i = 0; i < cut_count; ++i) {
      if (sep[i] < best[i]) return false;
    }
    return true;
  };
  const auto try_axis = [&](const glm::dvec3& n) {
    const double pa = glm::dot(n, a), pb = glm::dot(n, b), pc = glm::dot(n, c);
    const double gap = std::max(std::min({pa, pb, pc}), -std::max({pa, pb, pc})) - margin * glm::length(n);
    if (!(gap > 0.0)) return false;  // overlaps the centre's slab: separates at no scale
    const glm::dvec3 hn = glm::abs(h * n);
    const double l1 = hn.x + hn.y + hn.z, m = std::min({hn.x, hn.y, hn.z});
    for (std::size_t i = 0; i < cut_count; ++i) {
      const double k = l1 - corner_cuts[i] * m;
      if (k > 0.0) sep[i] = std::max(sep[i], gap / k);
    }
    return settled();
  };
  for (const glm::dvec3& n : dirs.faces) {
    if (try_axis(n)) return;
  }
  const glm::dvec3 e[3] = {b - a, c - b, a - c};
  if (try_axis(glm::cross(e[0], e[1]))) return;
  for (const glm::dvec3& edge : e) {
    for (const glm::dvec3& d : dirs.edges) {
      if (try_axis(glm::cross(edge, d))) return;
    }
  }
  for (std::size_t i = 0; i < cut_count; ++i) best[i] = std::min(best[i], sep[i]);
}

// The float mesh of c + s H Q_t: vertex (corner, r) = 3 corner + r for t > 0 (corner bits: axis i
// negative when bit i is set; r: the axis whose coordinate is cut to 1 - t), the corner alone for
// t = 0 (a box).
InnerPolytope polytope_mesh(const glm::dvec3& centre, const glm::dvec3& h, double s, double t) {
  InnerPolytope out;
  out.corner_cut = static_cast<float>(t);
  const bool cut = t > 0.0;
  const auto sign = [](int corner, int axis) { return (corner >> axis) & 1 ? -1.0 : 1.0; };
  for (int corner = 0; corner < 8; ++corner) {
    for (int r = 0; r < (cut ? 3 : 1); ++r) {
      glm::vec3 p;
      for (int i = 0; i < 3; ++i) {
        const double q = sign(corner, i) * (cut && i == r ? 1.0 - t : 1.0);
        p[i] = static_cast<float>(centre[i] + s * h[i] * q);  // nearest: within the margin
      }
      out.positions.push_back(p);
    }
  }
  const auto vertex = [&](int sa, int sb, int a, int b, int j, int sj, int r) {
    const int corner = (sa < 0 ? 1 << a : 0) | (sb < 0 ? 1 << b : 0) | (sj < 0 ? 1 << j : 0);
    return static_cast<std::uint32_t>(cut ? 3 * corner + r : corner);
  };
  // Each face j = +-1: its polygon counter-clockwise in the (a, b) = (j + 1, j + 2) plane, which
  // is counter-clockwise seen from outside for +j (e_a x e_b = e_j), reversed for -j.
  for (int j = 0; j < 3; ++j) {
    const int a = (j + 1) % 3, b = (j + 2) % 3;
    for (const int sj : {1, -1}) {
      std::vector<std::uint32_t> ring;
      if (cut) {
        ring = {vertex(1, 1, a, b, j, sj, b),  vertex(1, 1, a, b, j, sj, a),   vertex(-1, 1, a, b, j, sj, a),
                vertex(-1, 1, a, b, j, sj, b), vertex(-1, -1, a, b, j, sj, b), vertex(-1, -1, a, b, j, sj, a),
                vertex(1, -1, a, b, j, sj, a), vertex(1, -1, a, b, j, sj, b)};
      } else {
        ring = {vertex(1, 1, a, b, j, sj, 0), vertex(-1, 1, a, b, j, sj, 0), vertex(-1, -1, a, b, j, sj, 0),
                vertex(1, -1, a, b, j, sj, 0)};
      }
      if (sj < 0) std::reverse(ring.begin(), ring.end());
      for (std::size_t i = 1; i + 1 < ring.size(); ++i)
        out.indices.insert(out.indices.end(), {ring[0], ring[i], ring[i + 1]});
    }
  }
  if (cut) {
    // Corner triangles: (x, y, z)-cut vertices face outward at (+, +, +); a mirror through an odd
    // number of axes reverses them.
    for (std::uint32_t corner = 0; corner < 8; ++corner) {
      const bool odd = ((corner & 1) ^ ((corner >> 1) & 1) ^ ((corner >> 2) & 1)) != 0;
      const std::uint32_t v = 3 * corner;
      out.indices.insert(out.indices.end(), {v, odd ? v + 2 : v + 1, odd ? v + 1 : v + 2});
    }
  }
  return out;
}

double surface_area(const InnerPolytope& p) {
  double area = 0.0;
  for (std::size_t i = 0; i + 2 < p.indices.size(); i += 3) {
    const glm::dvec3 a(p.positions[p.indices[i]]), b(p.positions[p.indices[i + 1]]),
        c(p.positions[p.indices[i + 2]]);
    area += 0.5 * glm::length(glm::cross(b - a, c - a));
  }
  return area;
}

}  // namespace

std::optional<InnerPolytope> inner_polytope(std::span<const glm::vec3> positions,
                                            std::span<const std::uint32_t> indices) {
  const std::optional<detail::SolidExtent> extent = detail::solid_extent(positions, indices);
  if (!extent) return std::nullopt;
  const glm::dvec3 lo = extent->lo, hi = extent->hi, mean = extent->mean, half = (hi - lo) * 0.5;
  const double margin = extent->margin;
  const PolytopeDirections dirs = directions(half);
  const std::span<const std::uint32_t> used = extent->indices;
  const std::size_t triangles = used.size() / 3;

  std::optional<InnerPolytope> best;
  double best_area = 0.0;
  for (const glm::dvec3 centre : {(lo + hi) * 0.5, mean}) {
    std::array<double, cut_count> clear;
    clear.fill(1.0);
    for (std::size_t t = 0; t < triangles; ++t) {
      lower_clear_scales(glm::dvec3(positions[used[3 * t]]) - centre,
                         glm::dvec3(positions[used[3 * t + 1]]) - centre,
                         glm::dvec3(positions[used[3 * t + 2]]) - centre, half, dirs, margin, clear);
    }
    if (!(*std::max_element(clear.begin(), clear.end()) >= min_scale)) continue;
    // The centre lies off the surface by at least the smallest polytope: its winding number is an
    // integer to within far less than 0.5.
    if (!(std::abs(detail::winding_number(positions, used, centre)) >= 0.5)) continue;
    for (std::size_t i = 0; i < cut_count; ++i) {
      if (!(clear[i] >= min_scale)) continue;
      InnerPolytope p = polytope_mesh(centre, half, clear[i], corner_cuts[i]);
      const double area = surface_area(p);
      if (area > best_area) best = std::move(p), best_area = area;
    }
  }
  return best;
}

}  // namespace cullkit
