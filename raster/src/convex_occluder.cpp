// build_convex_occluder(): closedness, orientation and convexity of a mesh decided exactly, and
// its distinct face planes. Exactness matters here, not speed: draw_convex() relies on the mesh
// being a closed oriented surface (see occlusion_convex.cpp), and merging two triangles into one
// plane is only allowed when they are exactly coplanar. Float coordinates are dyadic rationals,
// so scaled by a common power of two they become integers; with at most 2^40 in magnitude, every
// orientation determinant below fits a signed 128-bit integer (differences < 2^41, cross products
// < 2^83, plane offsets and tests < 2^126).
#include <cullkit/raster/occlusion_buffer.hpp>
#include <cullkit/scene/weld.hpp>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

namespace cullkit {
namespace {

__extension__ typedef __int128 int128;

constexpr std::size_t max_triangles = 1024;
constexpr std::size_t max_vertices = 1024;
constexpr std::size_t max_planes = 32;
// Scaled coordinates stay below 2^40: a float has a 24-bit significand, so the exponents of the
// non-zero coordinates may span at most 40 - 24 = 16.
constexpr int max_exponent_span = 16;

struct IntPoint {
  std::int64_t x, y, z;
};

struct IntPlane {
  int128 nx, ny, nz, d;  // n . p = d on the plane, n = (b - a) x (c - a)
};

IntPlane plane_of(const IntPoint& a, const IntPoint& b, const IntPoint& c) noexcept {
  const int128 ux = b.x - a.x, uy = b.y - a.y, uz = b.z - a.z;
  const int128 vx = c.x - a.x, vy = c.y - a.y, vz = c.z - a.z;
  IntPlane p{uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx, 0};
  p.d = p.nx * a.x + p.ny * a.y + p.nz * a.z;
  return p;
}

// Sign of n . p - d: > 0 outside (the side n points to), 0 on the plane.
int side(const IntPlane& pl, const IntPoint& p) noexcept {
  const int128 s = pl.nx * p.x + pl.ny * p.y + pl.nz * p.z - pl.d;
  return s > 0 ? 1 : (s < 0 ? -1 : 0);
}

}  // namespace

bool build_convex_occluder(std::span<const glm::vec3> positions, std::span<const std::uint32_t> indices,
                           std::vector<glm::vec3>& vertices, std::vector<std::uint32_t>& planes) {
  std::vector<std::uint32_t> adjacent;
  return build_convex_occluder(positions, indices, vertices, planes, adjacent);
}

bool build_convex_occluder(std::span<const glm::vec3> positions, std::span<const std::uint32_t> indices,
                           std::vector<glm::vec3>& vertices, std::vector<std::uint32_t>& planes,
                           std::vector<std::uint32_t>& adjacent) {
  vertices.clear();
  planes.clear();
  adjacent.clear();
  const std::size_t triangles = indices.size() / 3;
  if (indices.size() % 3 != 0 || triangles < 4 || triangles > max_triangles) return false;
  // The common scale: every used coordinate times 2^shift is an integer below 2^40.
  int min_exponent = INT_MAX, max_exponent = INT_MIN;
  for (const std::uint32_t i : indices) {
    if (i >= positions.size()) return false;
    for (int k = 0; k < 3; ++k) {
      const float c = positions[i][k];
      if (!std::isfinite(c)) return false;
      if (c == 0.0f) continue;
      int e = 0;
      (void)std::frexp(c, &e);  // |c| = m 2^e, m in [0.5, 1): c = M 2^(e - 24), M an integer
      min_exponent = std::min(min_exponent, e);
      max_exponent = std::max(max_exponent, e);
    }
  }
  if (min_exponent == INT_MAX || max_exponent - min_exponent > max_exponent_span) return false;
  const int shift = 24 - min_exponent;
  const auto to_int = [shift](float c) {
    return static_cast<std::int64_t>(std::ldexp(static_cast<double>(c), shift));
  };

  // Weld by exact position. Scaling by 2^shift is exact and order-preserving on these floats, so
  // two corners have equal integer points exactly when their floats are equal (-0 and +0 alike:
  // both scale to 0), and the value order of weld_corners() is the integer points' order.
  std::vector<std::uint32_t> welded, first;
  if (!weld_corners(positions, indices, welded, first)) return false;
  std::vector<IntPoint> points(first.size());
  for (std::size_t w = 0; w < first.size(); ++w) {
    const glm::vec3& p = positions[indices[first[w]]];
    points[w] = {to_int(p.x), to_int(p.y), to_int(p.z)};
    vertices.push_back(p);
  }
  const auto fail = [&] {
    vertices.clear();
    planes.clear();
    adjacent.clear();
    return false;
  };
  if (points.size() < 4 || points.size() > max_vertices) return fail();

  // Closed and consistently oriented: every directed edge exactly once, and its reverse exactly
  // once (a degenerate triangle repeats a vertex and fails).
  // Each directed edge (a << 32 | b) with its triangle, sorted by edge.
  std::vector<std::pair<std::uint64_t, std::uint32_t>> edges;
  edges.reserve(indices.size());
  for (std::size_t t = 0; t < triangles; ++t) {
    for (int e = 0; e < 3; ++e) {
      const std::uint64_t a = welded[3 * t + static_cast<std::size_t>(e)];
      const std::uint64_t b = welded[3 * t + static_cast<std::size_t>((e + 1) % 3)];
      if (a == b) return fail();
      edges.emplace_back(a << 32 | b, static_cast<std::uint32_t>(t));
    }
  }
  std::sort(edges.begin(), edges.end());
  const auto same_edge = [](const auto& x, const auto& y) { return x.first == y.first; };
  if (std::adjacent_find(edges.begin(), edges.end(), same_edge) != edges.end()) return fail();
  // The triangle across each edge (the one holding its reverse).
  std::vector<std::uint32_t> across(edges.size());
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const std::uint64_t e = edges[i].first;
    const std::uint64_t reverse = (e << 32) | (e >> 32);
    const auto it =
        std::lower_bound(edges.begin(), edges.end(), std::pair<std::uint64_t, std::uint32_t>(reverse, 0));
    if (it == edges.end() || it->first != reverse) return fail();
    across[i] = it->second;
  }

  // Planes: convex when every vertex lies on one side (or on) of every face plane, the same side
  // for all (outside for none: outward; inside for none: inward, then every plane is turned).
  bool any_outside = false, any_inside = false;
  std::vector<IntPlane> face(triangles);
  for (std::size_t t = 0; t < triangles; ++t) {
    face[t] = plane_of(points[welded[3 * t]], points[welded[3 * t + 1]], points[welded[3 * t + 2]]);
    if (face[t].nx == 0 && face[t].ny == 0 && face[t].nz == 0) return fail();  // collinear
    for (const IntPoint& p : points) {
      const int s = side(face[t], p);
      any_outside |= s > 0;
      any_inside |= s < 0;
    }
    if (any_outside && any_inside) return fail();  // not convex
  }
  if (!any_inside && !any_outside) return fail();  // flat
  const bool inward = any_outside;
  // Distinct planes: a triangle joins a kept plane when its three vertices lie exactly on it
  // (on a convex solid, faces on one supporting plane all face the same way).
  std::vector<std::size_t> kept;
  std::vector<std::uint32_t> plane_of(triangles);
  for (std::size_t t = 0; t < triangles; ++t) {
    bool merged = false;
    for (std::size_t k = 0; k < kept.size(); ++k) {
      const IntPlane& pl = face[kept[k]];
      if (side(pl, points[welded[3 * t]]) == 0 && side(pl, points[welded[3 * t + 1]]) == 0 &&
          side(pl, points[welded[3 * t + 2]]) == 0) {
        plane_of[t] = static_cast<std::uint32_t>(k);
        merged = true;
        break;
      }
    }
    if (merged) continue;
    if (kept.size() == max_planes) return fail();
    plane_of[t] = static_cast<std::uint32_t>(kept.size());
    kept.push_back(t);
    planes.push_back(welded[3 * t]);
    planes.push_back(welded[3 * t + (inward ? 2 : 1)]);
    planes.push_back(welded[3 * t + (inward ? 1 : 2)]);
  }
  // Planes meeting along an edge of the mesh: on a convex solid the edges between a plane facing
  // the eye and one facing away are exactly the silhouette's (draw_convex).
  adjacent.assign(kept.size(), 0u);
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const std::uint32_t a = plane_of[edges[i].second], b = plane_of[across[i]];
    if (a != b) adjacent[a] |= 1u << b;
  }
  return true;
}

}  // namespace cullkit
