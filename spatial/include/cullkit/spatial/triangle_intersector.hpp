#pragma once
// RayIntersector over a TriangleMeshView, header-inline so index traversals inline it into their
// leaf loops (no out-of-line call per triangle). Records the barycentrics of the last accepted
// hit (the closest one after closest_hit).
#include <cullkit/scene/triangle.hpp>
#include <cullkit/spatial/primitive.hpp>

#include <glm/glm.hpp>

#include <array>
#include <cmath>
#include <limits>
#include <span>
#include <utility>
#include <vector>

namespace cullkit {

#if defined(__GNUC__)
#define CULLKIT_ALWAYS_INLINE [[gnu::always_inline]] inline
#else
#define CULLKIT_ALWAYS_INLINE inline
#endif

/// The per-ray part of the watertight test (Woop, Benthin, Wald 2013): the axis the ray runs
/// along most (kz), the other two in winding order, and the shear that maps the ray onto +kz.
/// Computing it once per ray saves two divisions and the axis choice per tested triangle.
struct WatertightRay {
  glm::vec3 origin{0.0f};     ///< Ray origin.
  glm::vec3 direction{0.0f};  ///< Ray direction this shear was computed for.
  int kx{0}, ky{1}, kz{2};    ///< Sheared axes.
  float sx{0.0f}, sy{0.0f};   ///< Shear dir[kx] / dir[kz], dir[ky] / dir[kz].
  bool valid{false};          ///< False for a zero or NaN direction (every test misses).

  /// Shear of `ray`.
  CULLKIT_ALWAYS_INLINE static WatertightRay of(const Ray& ray) noexcept {
    WatertightRay w;
    w.origin = ray.origin;
    w.direction = ray.direction;
    const glm::vec3& dir = ray.direction;
    const glm::vec3 ad = glm::abs(dir);
    w.kz = ad.x > ad.y ? (ad.x > ad.z ? 0 : 2) : (ad.y > ad.z ? 1 : 2);
    w.kx = w.kz == 2 ? 0 : w.kz + 1;
    w.ky = w.kx == 2 ? 0 : w.kx + 1;
    w.valid = dir[w.kz] != 0.0f;  // false for zero or NaN
    if (!w.valid) return w;
    if (dir[w.kz] < 0.0f) std::swap(w.kx, w.ky);  // keeps the winding
    w.sx = dir[w.kx] / dir[w.kz];
    w.sy = dir[w.ky] / dir[w.kz];
    return w;
  }
  /// True when this is the shear of `ray` (same origin and direction).
  [[nodiscard]] CULLKIT_ALWAYS_INLINE bool matches(const Ray& ray) const noexcept {
    return ray.direction == direction && ray.origin == origin;
  }
};

/// The edge functions u = cx by - cy bx, v = ax cy - ay cx, e = bx ay - by ax of the sheared
/// vertices recomputed in double: an exact float zero may be a rounding artefact on a shared
/// edge, while the products of floats are exact in double, where the sign is right.
CULLKIT_ALWAYS_INLINE void refine_edge_functions(float ax, float ay, float bx, float by, float cx, float cy,
                                                 float& u, float& v, float& e) noexcept {
  u = static_cast<float>(static_cast<double>(cx) * by - static_cast<double>(cy) * bx);
  v = static_cast<float>(static_cast<double>(ax) * cy - static_cast<double>(ay) * cx);
  e = static_cast<float>(static_cast<double>(bx) * ay - static_cast<double>(by) * ax);
}

/// Hit parameter of the ray of `w` on the plane of (a, b, c), from the plane equation in double:
/// t = n.(a - o) / n.d with n = (b - a) x (c - a). The float differences are exact in double, so
/// t is accurate to a few ulp even for long slivers far from the origin. False (t unset) when the
/// ray runs in the plane (ill-posed). Shared by the scalar and the 4-wide (RayBvh) tests, so both
/// give bit-identical t. Only rays passing inside the triangle get here (a few per ray).
[[nodiscard]] CULLKIT_ALWAYS_INLINE bool plane_hit_parameter(const WatertightRay& w, const glm::vec3& a,
                                                             const glm::vec3& b, const glm::vec3& c,
                                                             float& t) noexcept {
  const glm::dvec3 da(a);
  const glm::dvec3 n = glm::cross(glm::dvec3(b) - da, glm::dvec3(c) - da);
  const double along = glm::dot(n, glm::dvec3(w.direction));
  if (!(along != 0.0)) return false;  // In the plane: ill-posed, no hit.
  t = static_cast<float>(glm::dot(n, da - glm::dvec3(w.origin)) / along);
  return true;
}

/// Watertight ray-triangle test with the per-ray shear `w` of `ray` precomputed. The decision is
/// the one of scene/triangle.hpp's intersect_triangle (two triangles sharing an edge never both
/// miss a ray through it); the hit parameter comes from the plane equation in double,
/// t = n.(a - o) / n.d with n = (b - a) x (c - a): the float differences are exact in double, so
/// t is accurate to a few ulp even for long slivers far from the origin, where interpolating t
/// from the scaled barycentrics loses up to 1e-4 relative (measured on Sauerbraten_zdm2).
/// Both faces hit; true when t is in [ray.tmin, ray.tmax]; u, v are b's and c's weights.
[[nodiscard]] CULLKIT_ALWAYS_INLINE bool intersect_triangle_sheared(const WatertightRay& w, const Ray& ray,
                                                                    const glm::vec3& a, const glm::vec3& b,
                                                                    const glm::vec3& c,
                                                                    TriangleHit& hit) noexcept {
  if (!w.valid) return false;
  const glm::vec3 pa = a - w.origin;
  const glm::vec3 pb = b - w.origin;
  const glm::vec3 pc = c - w.origin;
  const float ax = pa[w.kx] - w.sx * pa[w.kz];
  const float ay = pa[w.ky] - w.sy * pa[w.kz];
  const float bx = pb[w.kx] - w.sx * pb[w.kz];
  const float by = pb[w.ky] - w.sy * pb[w.kz];
  const float cx = pc[w.kx] - w.sx * pc[w.kz];
  const float cy = pc[w.ky] - w.sy * pc[w.kz];
  float u = cx * by - cy * bx;
  float v = ax * cy - ay * cx;
  float e = bx * ay - by * ax;
  if (u == 0.0f || v == 0.0f || e == 0.0f) [[unlikely]] {
    refine_edge_functions(ax, ay, bx, by, cx, cy, u, v, e);
  }
  if ((u < 0.0f || v < 0.0f || e < 0.0f) && (u > 0.0f || v > 0.0f || e > 0.0f)) return false;
  const float det = u + v + e;
  if (!(det != 0.0f)) return false;  // Degenerate triangle seen edge-on.
  float t = 0.0f;
  if (!plane_hit_parameter(w, a, b, c, t)) return false;
  if (!(t >= ray.tmin && t <= ray.tmax)) return false;
  const float inv_det = 1.0f / det;
  hit = TriangleHit{t, v * inv_det, e * inv_det};
  return true;
}

/// intersect_triangle_sheared with the shear computed for this one call.
[[nodiscard]] inline bool intersect_triangle_precise(const Ray& ray, const glm::vec3& a, const glm::vec3& b,
                                                     const glm::vec3& c, TriangleHit& hit) noexcept {
  return intersect_triangle_sheared(WatertightRay::of(ray), ray, a, b, c, hit);
}

/// Intersector for triangle-level indices (primitive id = triangle index into `mesh`), using
/// intersect_triangle_precise.
struct TriangleIntersector {
  TriangleMeshView mesh;  ///< The triangles the index was built over.
  TriangleHit last{std::numeric_limits<float>::infinity(), 0.0f, 0.0f};  ///< Last hit found.
  WatertightRay shear{};  ///< Shear of the ray being traced (recomputed when the ray changes).

  /// Hit parameter of triangle `id`, or +infinity when the ray misses it within [tmin, tmax].
  CULLKIT_ALWAYS_INLINE float operator()(PrimitiveId id, const Ray& ray) noexcept {
    if (!shear.matches(ray)) [[unlikely]]
      shear = WatertightRay::of(ray);
    const std::uint32_t* tri = mesh.indices.data() + 3 * static_cast<std::size_t>(id);
    const glm::vec3* p = mesh.positions.data();
    TriangleHit h;
    if (intersect_triangle_sheared(shear, ray, p[tri[0]], p[tri[1]], p[tri[2]], h)) {
      last = h;
      return h.t;
    }
    return std::numeric_limits<float>::infinity();
  }
};

/// The vertices of every triangle gathered by triangle id (three vec3 in one 36-byte record), so
/// a ray query loads one contiguous record per tested triangle instead of an index triple plus
/// three scattered vertices. Build once per mesh (O(triangles)); read-only afterwards, so one
/// instance serves any number of threads.
class PreparedTriangles {
 public:
  /// Empty set.
  PreparedTriangles() = default;
  /// Gathers mesh's triangles; an index past positions gives a NaN vertex (never hit).
  explicit PreparedTriangles(const TriangleMeshView& mesh) : corners_(mesh.triangle_count()) {
    const glm::vec3 nan(std::numeric_limits<float>::quiet_NaN());
    for (std::size_t t = 0; t < corners_.size(); ++t) {
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t i = mesh.indices[3 * t + static_cast<std::size_t>(k)];
        corners_[t][static_cast<std::size_t>(k)] = i < mesh.positions.size() ? mesh.positions[i] : nan;
      }
    }
  }
  /// Gathers the triangles in the given order: slot i holds triangle order[i] (e.g. a BVH's
  /// leaf_ids(), for closest_hit_by_leaf_slot); an order entry past the mesh gives NaN vertices.
  PreparedTriangles(const TriangleMeshView& mesh, std::span<const PrimitiveId> order)
      : corners_(order.size()) {
    const glm::vec3 nan(std::numeric_limits<float>::quiet_NaN());
    const std::size_t count = mesh.triangle_count();
    for (std::size_t slot = 0; slot < order.size(); ++slot) {
      const std::size_t t = order[slot];
      for (std::size_t k = 0; k < 3; ++k) {
        const std::uint32_t i = t < count ? mesh.indices[3 * t + k] : 0xffffffffu;
        corners_[slot][k] = i < mesh.positions.size() ? mesh.positions[i] : nan;
      }
    }
  }
  /// The three vertices of triangle t (t < size()).
  [[nodiscard]] const std::array<glm::vec3, 3>& operator[](std::size_t t) const noexcept {
    return corners_[t];
  }
  /// Number of triangles.
  [[nodiscard]] std::size_t size() const noexcept { return corners_.size(); }

 private:
  std::vector<std::array<glm::vec3, 3>> corners_;
};

/// Intersector over PreparedTriangles (primitive id = triangle index), same test and results as
/// TriangleIntersector; the fast path for triangle-level ray queries.
struct PreparedTriangleIntersector {
  const PreparedTriangles* triangles;                                    ///< Must outlive the query.
  TriangleHit last{std::numeric_limits<float>::infinity(), 0.0f, 0.0f};  ///< Last hit found.
  WatertightRay shear{};  ///< Shear of the ray being traced (recomputed when the ray changes).

  /// Hit parameter of triangle `id`, or +infinity when the ray misses it within [tmin, tmax].
  CULLKIT_ALWAYS_INLINE float operator()(PrimitiveId id, const Ray& ray) noexcept {
    if (!shear.matches(ray)) [[unlikely]]
      shear = WatertightRay::of(ray);
    const std::array<glm::vec3, 3>& v = (*triangles)[id];
    TriangleHit h;
    if (intersect_triangle_sheared(shear, ray, v[0], v[1], v[2], h)) {
      last = h;
      return h.t;
    }
    return std::numeric_limits<float>::infinity();
  }
};

}  // namespace cullkit
