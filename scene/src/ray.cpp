// Ray intersection with boxes and balls: robust slab test, sphere, oriented box.
#include <cullkit/scene/ray.hpp>

#include <cfloat>
#include <cmath>

namespace cullkit {

namespace {

// gamma(3) = 3u / (1 - 3u) with unit roundoff u = 2^-24 (Pharr et al., PBRT 3.9): bounds the
// relative error of (bound - origin) * (1 / direction).
constexpr float kGamma3 = 3.0f * (FLT_EPSILON * 0.5f) / (1.0f - 3.0f * (FLT_EPSILON * 0.5f));

// Slab test of origin + t dir against [lo, hi] with the interval widened for rounding (Ize 2013).
bool slab_test(const glm::vec3& origin, const glm::vec3& dir, const glm::vec3& lo, const glm::vec3& hi,
               float tmin, float tmax, RayInterval& out) noexcept {
  float t_near = tmin;
  float t_far = tmax;
  for (int k = 0; k < 3; ++k) {
    if (dir[k] == 0.0f) {
      // Parallel to the slab: either always inside it (also exactly on a bounding plane, as the
      // box is closed) or never. Handled apart because 0 * inf would be NaN.
      if (!(origin[k] >= lo[k] && origin[k] <= hi[k])) return false;
      continue;
    }
    const float inv = 1.0f / dir[k];
    float t0 = (lo[k] - origin[k]) * inv;
    float t1 = (hi[k] - origin[k]) * inv;
    if (t0 > t1) std::swap(t0, t1);
    // Widen outwards by the worst-case relative rounding error of both terms.
    t0 -= std::abs(t0) * (2.0f * kGamma3);
    t1 += std::abs(t1) * (2.0f * kGamma3);
    // Written so that a NaN (NaN origin or direction) never narrows into a false hit.
    t_near = t0 > t_near ? t0 : t_near;
    t_far = t1 < t_far ? t1 : t_far;
    if (!(t0 == t0) || !(t1 == t1)) return false;
  }
  if (!(t_near <= t_far)) return false;
  out = RayInterval{t_near, t_far};
  return true;
}

}  // namespace

bool intersect(const Ray& ray, const Aabb& box, RayInterval& out) noexcept {
  if (box.empty()) return false;
  return slab_test(ray.origin, ray.direction, box.min, box.max, ray.tmin, ray.tmax, out);
}

bool intersect(const Ray& ray, const Sphere& sphere, RayInterval& out) noexcept {
  if (sphere.empty()) return false;
  const glm::vec3& d = ray.direction;
  const glm::vec3 f = ray.origin - sphere.center;
  const float a = glm::dot(d, d);
  const float r2 = sphere.radius * sphere.radius;
  if (!(a > 0.0f)) {
    // A zero direction is a point: inside for the whole interval or never.
    if (!(glm::dot(f, f) <= r2) || !(ray.tmin <= ray.tmax)) return false;
    out = RayInterval{ray.tmin, ray.tmax};
    return true;
  }
  // Haines et al., "Precision improvements for ray/sphere intersection" (Ray Tracing Gems 7):
  // the discriminant from the perpendicular offset avoids cancellation of b^2 - ac.
  const float b = glm::dot(f, d);
  const glm::vec3 perp = f - d * (b / a);
  const float disc = r2 - glm::dot(perp, perp);
  // A small relative slack keeps grazing rays conservative.
  if (disc < -r2 * (8.0f * FLT_EPSILON)) return false;
  const float root = std::sqrt(std::max(disc, 0.0f) * a);
  const float q = b >= 0.0f ? -(b + root) : -(b - root);
  float t0;
  float t1;
  if (q == 0.0f) {
    t0 = t1 = -b / a;
  } else {
    t0 = (glm::dot(f, f) - r2) / q;
    t1 = q / a;
  }
  if (t0 > t1) std::swap(t0, t1);
  t0 -= std::abs(t0) * (16.0f * FLT_EPSILON);
  t1 += std::abs(t1) * (16.0f * FLT_EPSILON);
  const float t_near = t0 > ray.tmin ? t0 : ray.tmin;
  const float t_far = t1 < ray.tmax ? t1 : ray.tmax;
  if (!(t_near <= t_far)) return false;
  out = RayInterval{t_near, t_far};
  return true;
}

bool intersect(const Ray& ray, const Obb& box, RayInterval& out) noexcept {
  if (box.empty()) return false;
  // Into the box frame (axes are orthonormal, so the transpose is the inverse).
  const glm::vec3 rel = ray.origin - box.center;
  const glm::vec3 o(glm::dot(rel, box.axes[0]), glm::dot(rel, box.axes[1]), glm::dot(rel, box.axes[2]));
  const glm::vec3 d(glm::dot(ray.direction, box.axes[0]), glm::dot(ray.direction, box.axes[1]),
                    glm::dot(ray.direction, box.axes[2]));
  // The frame change rounds by a few ulp of |rel| and of the extents; widen the box by that.
  const float slack = (glm::length(rel) + box.half_extents.x + box.half_extents.y + box.half_extents.z) *
                      (4.0f * FLT_EPSILON);
  const glm::vec3 h = box.half_extents + glm::vec3(slack);
  return slab_test(o, d, -h, h, ray.tmin, ray.tmax, out);
}

}  // namespace cullkit
