#pragma once
// Rays origin + t * direction for t in [tmin, tmax]. Directions need not be unit length; t is then
// measured in multiples of |direction|.
#include <cullkit/scene/aabb.hpp>
#include <cullkit/scene/obb.hpp>
#include <cullkit/scene/sphere.hpp>

#include <glm/glm.hpp>

#include <limits>

namespace cullkit {

/// A ray segment.
struct Ray {
  glm::vec3 origin{0.0f};                              ///< Start point.
  glm::vec3 direction{0.0f, 0.0f, -1.0f};              ///< Direction (not necessarily unit).
  float tmin{0.0f};                                    ///< Nearest accepted parameter.
  float tmax{std::numeric_limits<float>::infinity()};  ///< Farthest accepted parameter.
};

/// Parameter interval [t_near, t_far] where a ray is inside a volume.
struct RayInterval {
  float t_near;  ///< Entry parameter (clamped to ray.tmin).
  float t_far;   ///< Exit parameter (clamped to ray.tmax).
};

/// Robust slab test: handles zero direction components (rays parallel to slabs, also on the slab
/// plane), infinities and NaN-free 1/0 arithmetic; the interval is widened by 2 ulp-style margins
/// (Ize 2013) so that a hit is never missed due to rounding. False when the ray misses.
/// Each slab's [t0, t1] is widened by 2 gamma(3) |t| (gamma(3) = 3u/(1-3u), u = 2^-24); the
/// result is clamped to [tmin, tmax]. A zero direction is a point test. NaN in the ray: miss.
[[nodiscard]] bool intersect(const Ray& ray, const Aabb& box, RayInterval& out) noexcept;
/// Ray against a closed ball. False when it misses. Discriminant from the perpendicular offset
/// (Ray Tracing Gems ch. 7) for precision; grazing rays within 8 ulp of r^2 count as hits.
[[nodiscard]] bool intersect(const Ray& ray, const Sphere& sphere, RayInterval& out) noexcept;
/// Ray against an oriented box (slab test in the box frame). False when it misses. The box is
/// widened by 4 ulp of the frame-change magnitude so rounding of the rotation never loses a hit.
[[nodiscard]] bool intersect(const Ray& ray, const Obb& box, RayInterval& out) noexcept;

}  // namespace cullkit
