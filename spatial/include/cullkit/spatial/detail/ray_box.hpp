#pragma once
// Inline ray-box slab test used by every index's ray traversal (the hot loop), with the inverse
// direction precomputed once per ray. Conservative: the exit distance is widened by 4 ulp
// (Ize 2013, "Robust BVH ray traversal") so rounding never drops a box the ray really enters.
#include <cullkit/scene/aabb.hpp>
#include <cullkit/scene/ray.hpp>

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cullkit::detail {

/// Per-ray precomputation for slab tests.
struct RayBoxTester {
  glm::vec3 origin;
  glm::vec3 inv;
  int sign[3];

  explicit RayBoxTester(const Ray& ray) noexcept : origin(ray.origin) {
    for (int a = 0; a < 3; ++a) {
      // 1/0 = +-inf is intended; -0 gives -inf, keeping the sign bit meaningful.
      inv[a] = 1.0f / ray.direction[a];
      sign[a] = std::signbit(inv[a]) ? 1 : 0;
    }
  }

  /// Entry/exit of the box clamped to [t0, t1]; false when the ray misses it there.
#if defined(__GNUC__)
  [[gnu::always_inline]]
#endif
  [[nodiscard]] bool
  hit(const glm::vec3& bmin, const glm::vec3& bmax, float t0, float t1, float& t_enter,
      float& t_exit) const noexcept {
    constexpr float widen = 1.0f + 8.0f * std::numeric_limits<float>::epsilon();
    float lo = t0;
    float hi = t1;
    for (int a = 0; a < 3; ++a) {
      const float near_plane = sign[a] ? bmax[a] : bmin[a];
      const float far_plane = sign[a] ? bmin[a] : bmax[a];
      const float tn = (near_plane - origin[a]) * inv[a];
      const float tf = (far_plane - origin[a]) * widen * inv[a];
      // Origin on a slab plane with a zero direction component gives 0 * inf = NaN: the ray is
      // inside that slab (the closed box contains the plane). A comparison with NaN is false,
      // so these selects keep lo / hi then, without a branch (they compile to maxss / minss).
      lo = tn > lo ? tn : lo;
      hi = tf < hi ? tf : hi;
    }
    t_enter = lo;
    t_exit = hi;
    return lo <= hi;
  }
  /// Box overload.
#if defined(__GNUC__)
  [[gnu::always_inline]]
#endif
  [[nodiscard]] bool
  hit(const Aabb& b, float t0, float t1, float& t_enter, float& t_exit) const noexcept {
    return hit(b.min, b.max, t0, t1, t_enter, t_exit);
  }
};

/// True when a ray can be traced: finite origin and direction, non-zero direction, tmin <= tmax.
[[nodiscard]] inline bool ray_is_traceable(const Ray& r) noexcept {
  const bool finite = std::isfinite(r.origin.x) && std::isfinite(r.origin.y) && std::isfinite(r.origin.z) &&
                      std::isfinite(r.direction.x) && std::isfinite(r.direction.y) &&
                      std::isfinite(r.direction.z);
  return finite && (r.direction.x != 0.0f || r.direction.y != 0.0f || r.direction.z != 0.0f) &&
         r.tmin <= r.tmax && !std::isnan(r.tmin) && !std::isnan(r.tmax);
}

/// True when an intersector's t is a hit: finite and within [tmin, tmax] (a miss is +inf).
[[nodiscard]] inline bool accepts(const Ray& r, float t) noexcept {
  return t >= r.tmin && t <= r.tmax && t < std::numeric_limits<float>::infinity();
}

/// Squared distance from p to a box (0 inside).
[[nodiscard]] inline float box_distance_squared(const Aabb& b, const glm::vec3& p) noexcept {
  const glm::vec3 d = glm::max(glm::max(b.min - p, p - b.max), glm::vec3(0.0f));
  return glm::dot(d, d);
}
/// True when closed boxes share a point.
[[nodiscard]] inline bool boxes_overlap(const Aabb& a, const Aabb& b) noexcept {
  return a.min.x <= b.max.x && b.min.x <= a.max.x && a.min.y <= b.max.y && b.min.y <= a.max.y &&
         a.min.z <= b.max.z && b.min.z <= a.max.z;
}
/// True when the closed ball and the closed box share a point.
[[nodiscard]] inline bool sphere_box_overlap(const Sphere& s, const Aabb& b) noexcept {
  return box_distance_squared(b, s.center) <= s.radius * s.radius;
}

}  // namespace cullkit::detail
