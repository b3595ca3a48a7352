#pragma once
// RayIntersector over a TriangleMeshView, header-inline so index traversals inline it into their
// leaf loops (no out-of-line call per triangle). Records the barycentrics of the last accepted
// hit (the closest one after closest_hit).
#include <cullkit/scene/triangle.hpp>
#include <cullkit/spatial/primitive.hpp>

#include <glm/glm.hpp>

#include <cmath>
#include <limits>
#include <utility>

namespace cullkit {

/// Watertight ray-triangle test (Woop, Benthin, Wald 2013; the decision is the one of
/// scene/triangle.hpp's intersect_triangle, so two triangles sharing an edge never both miss a
/// ray through it), but the hit parameter comes from the plane equation in double,
/// t = n.(a - o) / n.d with n = (b - a) x (c - a): the float differences are exact in double, so
/// t is accurate to a few ulp even for long slivers far from the origin, where interpolating t
/// from the scaled barycentrics loses up to 1e-4 relative (measured on Sauerbraten_zdm2).
/// Both faces hit; true when t is in [ray.tmin, ray.tmax]; u, v are b's and c's weights.
[[nodiscard]] inline bool intersect_triangle_precise(const Ray& ray, const glm::vec3& a, const glm::vec3& b,
                                                     const glm::vec3& c, TriangleHit& hit) noexcept {
  const glm::vec3& dir = ray.direction;
  const glm::vec3 ad = glm::abs(dir);
  int kz = ad.x > ad.y ? (ad.x > ad.z ? 0 : 2) : (ad.y > ad.z ? 1 : 2);
  int kx = kz == 2 ? 0 : kz + 1;
  int ky = kx == 2 ? 0 : kx + 1;
  if (!(dir[kz] != 0.0f)) return false;   // Zero or NaN direction.
  if (dir[kz] < 0.0f) std::swap(kx, ky);  // Keeps the winding.
  const float sx = dir[kx] / dir[kz];
  const float sy = dir[ky] / dir[kz];
  const glm::vec3 pa = a - ray.origin;
  const glm::vec3 pb = b - ray.origin;
  const glm::vec3 pc = c - ray.origin;
  const float ax = pa[kx] - sx * pa[kz];
  const float ay = pa[ky] - sy * pa[kz];
  const float bx = pb[kx] - sx * pb[kz];
  const float by = pb[ky] - sy * pb[kz];
  const float cx = pc[kx] - sx * pc[kz];
  const float cy = pc[ky] - sy * pc[kz];
  float u = cx * by - cy * bx;
  float v = ax * cy - ay * cx;
  float w = bx * ay - by * ax;
  if (u == 0.0f || v == 0.0f || w == 0.0f) [[unlikely]] {
    // An exact zero may be a rounding artefact on a shared edge: the products of floats are
    // exact in double, where the sign is right.
    u = static_cast<float>(static_cast<double>(cx) * by - static_cast<double>(cy) * bx);
    v = static_cast<float>(static_cast<double>(ax) * cy - static_cast<double>(ay) * cx);
    w = static_cast<float>(static_cast<double>(bx) * ay - static_cast<double>(by) * ax);
  }
  if ((u < 0.0f || v < 0.0f || w < 0.0f) && (u > 0.0f || v > 0.0f || w > 0.0f)) return false;
  const float det = u + v + w;
  if (!(det != 0.0f)) return false;  // Degenerate triangle seen edge-on (or NaN).
  // Only rays that pass inside reach here (a few per ray): the double plane equation is cheap.
  const glm::dvec3 da(a);
  const glm::dvec3 n = glm::cross(glm::dvec3(b) - da, glm::dvec3(c) - da);
  const double along = glm::dot(n, glm::dvec3(dir));
  if (!(along != 0.0)) return false;  // In the plane: ill-posed, no hit.
  const auto t = static_cast<float>(glm::dot(n, da - glm::dvec3(ray.origin)) / along);
  if (!(t >= ray.tmin && t <= ray.tmax)) return false;
  const float inv_det = 1.0f / det;
  hit = TriangleHit{t, v * inv_det, w * inv_det};
  return true;
}

/// Intersector for triangle-level indices (primitive id = triangle index into `mesh`), using
/// intersect_triangle_precise.
struct TriangleIntersector {
  TriangleMeshView mesh;  ///< The triangles the index was built over.
  TriangleHit last{std::numeric_limits<float>::infinity(), 0.0f, 0.0f};  ///< Last hit found.

  /// Hit parameter of triangle `id`, or +infinity when the ray misses it within [tmin, tmax].
  float operator()(PrimitiveId id, const Ray& ray) noexcept {
    const std::uint32_t* tri = mesh.indices.data() + 3 * static_cast<std::size_t>(id);
    const glm::vec3* p = mesh.positions.data();
    TriangleHit h;
    if (intersect_triangle_precise(ray, p[tri[0]], p[tri[1]], p[tri[2]], h)) {
      last = h;
      return h.t;
    }
    return std::numeric_limits<float>::infinity();
  }
};

}  // namespace cullkit
