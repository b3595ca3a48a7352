// Procedural meshes. Convex solids (platonic solids, boxes) are built by one routine that finds
// the supporting planes of their vertex set, so no hand-written face tables can be mis-wound.
#include <cullkit/scene/mesh_generators.hpp>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace cullkit {

namespace {

/// Triangulated convex hull of a small point set whose points are all hull vertices (no three
/// collinear on a face boundary). Faces are found as planes through three points with every other
/// point behind them; each face polygon is ordered counter-clockwise seen from outside and fanned.
/// O(n^4) but only used for n <= 20.
Primitive convex_polytope(const std::vector<glm::vec3>& pts) {
  Primitive p;
  p.positions = pts;
  const std::size_t n = pts.size();
  glm::vec3 centroid(0.0f);
  for (const glm::vec3& q : pts) centroid += q;
  centroid /= static_cast<float>(n);
  std::vector<std::vector<std::uint32_t>> faces;
  constexpr float eps = 1e-4f;
  for (std::uint32_t i = 0; i < n; ++i) {
    for (std::uint32_t j = i + 1; j < n; ++j) {
      for (std::uint32_t k = j + 1; k < n; ++k) {
        glm::vec3 normal = glm::cross(pts[j] - pts[i], pts[k] - pts[i]);
        const float len = glm::length(normal);
        if (len < eps) continue;
        normal /= len;
        if (glm::dot(normal, pts[i] - centroid) < 0.0f) normal = -normal;
        const float d = glm::dot(normal, pts[i]);
        std::vector<std::uint32_t> on_plane;
        bool supporting = true;
        for (std::uint32_t m = 0; m < n && supporting; ++m) {
          const float s = glm::dot(normal, pts[m]) - d;
          if (s > eps) supporting = false;
          if (std::abs(s) <= eps) on_plane.push_back(m);
        }
        // Each face is found once per vertex triple; keep it only from its smallest triple.
        if (!supporting || on_plane[0] != i || on_plane[1] != j || on_plane[2] != k) continue;
        // Order counter-clockwise around the outward normal.
        glm::vec3 c(0.0f);
        for (std::uint32_t m : on_plane) c += pts[m];
        c /= static_cast<float>(on_plane.size());
        const glm::vec3 u = glm::normalize(pts[on_plane[0]] - c);
        const glm::vec3 w = glm::cross(normal, u);
        std::sort(on_plane.begin(), on_plane.end(), [&](std::uint32_t a, std::uint32_t b) {
          const glm::vec3 da = pts[a] - c, db = pts[b] - c;
          return std::atan2(glm::dot(da, w), glm::dot(da, u)) < std::atan2(glm::dot(db, w), glm::dot(db, u));
        });
        faces.push_back(std::move(on_plane));
      }
    }
  }
  for (const auto& f : faces) {
    for (std::size_t t = 1; t + 1 < f.size(); ++t) {
      p.indices.insert(p.indices.end(), {f[0], f[t], f[t + 1]});
    }
  }
  compute_vertex_normals(p);
  return p;
}

std::vector<glm::vec3> platonic_vertices(PlatonicSolid solid) {
  const float phi = std::numbers::phi_v<float>;
  std::vector<glm::vec3> v;
  auto cyclic = [&v](float a, float b) {  // all sign choices of (0, a, b) and its cyclic shifts
    for (float sa : {-1.0f, 1.0f}) {
      for (float sb : {-1.0f, 1.0f}) {
        v.emplace_back(0.0f, sa * a, sb * b);
        v.emplace_back(sa * a, sb * b, 0.0f);
        v.emplace_back(sb * b, 0.0f, sa * a);
      }
    }
  };
  auto cube = [&v] {
    for (float x : {-1.0f, 1.0f})
      for (float y : {-1.0f, 1.0f})
        for (float z : {-1.0f, 1.0f}) v.emplace_back(x, y, z);
  };
  switch (solid) {
    case PlatonicSolid::tetrahedron:
      v = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
      break;
    case PlatonicSolid::cube:
      cube();
      break;
    case PlatonicSolid::octahedron:
      v = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
      break;
    case PlatonicSolid::dodecahedron:
      cube();
      cyclic(1.0f / phi, phi);
      break;
    case PlatonicSolid::icosahedron:
      cyclic(1.0f, phi);
      break;
  }
  for (glm::vec3& p : v) p = glm::normalize(p);  // circumradius 1
  return v;
}

void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("mesh generator: ") + what);
}

bool finite_positive(float v) noexcept {
  return std::isfinite(v) && v > 0.0f;
}

}  // namespace

Primitive make_platonic(PlatonicSolid solid) {
  return convex_polytope(platonic_vertices(solid));
}

PolyhedronCounts platonic_counts(PlatonicSolid solid) noexcept {
  int p = 3, q = 3;
  switch (solid) {
    case PlatonicSolid::tetrahedron:
      p = 3;
      q = 3;
      break;
    case PlatonicSolid::cube:
      p = 4;
      q = 3;
      break;
    case PlatonicSolid::octahedron:
      p = 3;
      q = 4;
      break;
    case PlatonicSolid::dodecahedron:
      p = 5;
      q = 3;
      break;
    case PlatonicSolid::icosahedron:
      p = 3;
      q = 5;
      break;
  }
  // Euler V - E + F = 2 with 2E = pF = qV gives F = 4q / (4 - (p-2)(q-2)) (denominator = 2p+2q-pq).
  const int faces = 4 * q / (4 - (p - 2) * (q - 2));
  return {p * faces / q, p * faces / 2, faces};
}

Primitive make_box(const glm::vec3& half_extents) {
  require(std::isfinite(half_extents.x) && std::isfinite(half_extents.y) && std::isfinite(half_extents.z) &&
              half_extents.x >= 0.0f && half_extents.y >= 0.0f && half_extents.z >= 0.0f,
          "box half extents must be finite and >= 0");
  // Four vertices per face with the face normal, so the box shades flat (8 shared corners with
  // averaged normals would shade it like a rounded blob). Corners coincide exactly between
  // faces, so position welding still sees a closed, consistently oriented surface.
  Primitive p;
  p.positions.reserve(24);
  p.normals.reserve(24);
  p.indices.reserve(36);
  for (int axis = 0; axis < 3; ++axis) {
    for (float sign : {-1.0f, 1.0f}) {
      glm::vec3 n(0.0f), u(0.0f), v(0.0f);
      n[axis] = sign;
      u[(axis + 1) % 3] = 1.0f;
      v[(axis + 2) % 3] = 1.0f;
      // cross(u, v) = +axis: (-,-), (+,-), (+,+), (-,+) runs counter-clockwise around +axis.
      const float du[4] = {-1.0f, 1.0f, 1.0f, -1.0f}, dv[4] = {-1.0f, -1.0f, 1.0f, 1.0f};
      const auto base = static_cast<std::uint32_t>(p.positions.size());
      for (int k = 0; k < 4; ++k) {
        p.positions.push_back((n + du[k] * u + dv[k] * v) * half_extents);
        p.normals.push_back(n);
      }
      if (sign > 0.0f) {
        p.indices.insert(p.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
      } else {
        p.indices.insert(p.indices.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
      }
    }
  }
  return p;
}

Primitive make_uv_sphere(float radius, int slices, int stacks) {
  require(finite_positive(radius), "sphere radius must be finite and > 0");
  require(slices >= 3 && stacks >= 2 && slices <= 4096 && stacks <= 4096,
          "sphere needs 3 <= slices <= 4096 and 2 <= stacks <= 4096");
  Primitive p;
  const auto s = static_cast<std::uint32_t>(slices);
  const auto rings = static_cast<std::uint32_t>(stacks - 1);
  p.positions.emplace_back(0.0f, radius, 0.0f);  // north pole, index 0
  for (std::uint32_t r = 0; r < rings; ++r) {
    const float theta = std::numbers::pi_v<float> * static_cast<float>(r + 1) / static_cast<float>(stacks);
    for (std::uint32_t k = 0; k < s; ++k) {
      const float phi = 2.0f * std::numbers::pi_v<float> * static_cast<float>(k) / static_cast<float>(slices);
      p.positions.emplace_back(radius * std::sin(theta) * std::cos(phi), radius * std::cos(theta),
                               -radius * std::sin(theta) * std::sin(phi));
    }
  }
  const std::uint32_t south = static_cast<std::uint32_t>(p.positions.size());
  p.positions.emplace_back(0.0f, -radius, 0.0f);
  auto ring = [s](std::uint32_t r, std::uint32_t k) { return 1 + r * s + k % s; };
  // phi grows counter-clockwise seen from +y (x -> -z), so (pole, k, k+1) faces outward.
  for (std::uint32_t k = 0; k < s; ++k) p.indices.insert(p.indices.end(), {0, ring(0, k), ring(0, k + 1)});
  for (std::uint32_t r = 0; r + 1 < rings; ++r) {
    for (std::uint32_t k = 0; k < s; ++k) {
      const std::uint32_t a = ring(r, k), b = ring(r, k + 1), c = ring(r + 1, k), d = ring(r + 1, k + 1);
      p.indices.insert(p.indices.end(), {a, c, d, a, d, b});
    }
  }
  for (std::uint32_t k = 0; k < s; ++k) {
    p.indices.insert(p.indices.end(), {south, ring(rings - 1, k + 1), ring(rings - 1, k)});
  }
  p.normals.reserve(p.positions.size());
  for (const glm::vec3& v : p.positions) p.normals.push_back(v / radius);
  return p;
}

Primitive make_torus(float major_radius, float minor_radius, int major_segments, int minor_segments) {
  require(finite_positive(major_radius) && finite_positive(minor_radius) && minor_radius < major_radius,
          "torus needs finite radii with 0 < minor < major");
  require(major_segments >= 3 && minor_segments >= 3 && major_segments <= 4096 && minor_segments <= 4096,
          "torus segment counts must be in [3, 4096]");
  Primitive p;
  const auto M = static_cast<std::uint32_t>(major_segments), m = static_cast<std::uint32_t>(minor_segments);
  for (std::uint32_t i = 0; i < M; ++i) {
    const float u = 2.0f * std::numbers::pi_v<float> * static_cast<float>(i) / static_cast<float>(M);
    const glm::vec3 radial(std::cos(u), 0.0f, -std::sin(u));
    for (std::uint32_t j = 0; j < m; ++j) {
      const float v = 2.0f * std::numbers::pi_v<float> * static_cast<float>(j) / static_cast<float>(m);
      const glm::vec3 n = radial * std::cos(v) + glm::vec3(0.0f, std::sin(v), 0.0f);
      p.positions.push_back(radial * major_radius + n * minor_radius);
      p.normals.push_back(n);
    }
  }
  auto at = [M, m](std::uint32_t i, std::uint32_t j) { return (i % M) * m + j % m; };
  for (std::uint32_t i = 0; i < M; ++i) {
    for (std::uint32_t j = 0; j < m; ++j) {
      const std::uint32_t a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
      p.indices.insert(p.indices.end(), {a, b, c, a, c, d});
    }
  }
  return p;
}

Primitive make_grid(int nx, int nz, float size_x, float size_z) {
  require(nx >= 1 && nz >= 1 && nx <= 65535 && nz <= 65535, "grid cell counts must be in [1, 65535]");
  require(finite_positive(size_x) && finite_positive(size_z), "grid size must be finite and > 0");
  Primitive p;
  const auto cx = static_cast<std::uint32_t>(nx), cz = static_cast<std::uint32_t>(nz);
  for (std::uint32_t i = 0; i <= cx; ++i) {
    for (std::uint32_t k = 0; k <= cz; ++k) {
      p.positions.emplace_back(size_x * (static_cast<float>(i) / static_cast<float>(nx) - 0.5f), 0.0f,
                               size_z * (static_cast<float>(k) / static_cast<float>(nz) - 0.5f));
      p.normals.emplace_back(0.0f, 1.0f, 0.0f);
    }
  }
  auto at = [cz](std::uint32_t i, std::uint32_t k) { return i * (cz + 1) + k; };
  for (std::uint32_t i = 0; i < cx; ++i) {
    for (std::uint32_t k = 0; k < cz; ++k) {
      // (x, z), (x, z+1), (x+1, z) is counter-clockwise seen from +y.
      p.indices.insert(p.indices.end(),
                       {at(i, k), at(i, k + 1), at(i + 1, k), at(i + 1, k), at(i, k + 1), at(i + 1, k + 1)});
    }
  }
  return p;
}

}  // namespace cullkit
