// Watertight ray-triangle intersection (Woop, Benthin, Wald, JCGT 2013).
#include <cullkit/scene/triangle.hpp>

#include <cmath>
#include <utility>

namespace cullkit {

bool intersect_triangle(const Ray& ray, const glm::vec3& a, const glm::vec3& b, const glm::vec3& c,
                        TriangleHit& hit) noexcept {
  const glm::vec3& dir = ray.direction;
  // kz: the dimension where the direction is largest; the ray is sheared to run along +z there.
  const glm::vec3 ad = glm::abs(dir);
  int kz = ad.x > ad.y ? (ad.x > ad.z ? 0 : 2) : (ad.y > ad.z ? 1 : 2);
  int kx = (kz + 1) % 3;
  int ky = (kx + 1) % 3;
  if (!(dir[kz] != 0.0f)) return false;   // Zero or NaN direction.
  if (dir[kz] < 0.0f) std::swap(kx, ky);  // Keeps the winding.
  const float sx = dir[kx] / dir[kz];
  const float sy = dir[ky] / dir[kz];
  const float sz = 1.0f / dir[kz];

  const glm::vec3 pa = a - ray.origin;
  const glm::vec3 pb = b - ray.origin;
  const glm::vec3 pc = c - ray.origin;
  const float ax = pa[kx] - sx * pa[kz];
  const float ay = pa[ky] - sy * pa[kz];
  const float bx = pb[kx] - sx * pb[kz];
  const float by = pb[ky] - sy * pb[kz];
  const float cx = pc[kx] - sx * pc[kz];
  const float cy = pc[ky] - sy * pc[kz];

  // Scaled barycentrics (2D edge functions); U weighs a, V weighs b, W weighs c.
  float u = cx * by - cy * bx;
  float v = ax * cy - ay * cx;
  float w = bx * ay - by * ax;
  // An exact zero may be a rounding artefact on a shared edge: recompute in double, where the
  // products of floats are exact and the sign is right.
  if (u == 0.0f || v == 0.0f || w == 0.0f) {
    u = static_cast<float>(static_cast<double>(cx) * by - static_cast<double>(cy) * bx);
    v = static_cast<float>(static_cast<double>(ax) * cy - static_cast<double>(ay) * cx);
    w = static_cast<float>(static_cast<double>(bx) * ay - static_cast<double>(by) * ax);
  }
  if ((u < 0.0f || v < 0.0f || w < 0.0f) && (u > 0.0f || v > 0.0f || w > 0.0f)) return false;
  const float det = u + v + w;
  if (!(det != 0.0f)) return false;  // Degenerate triangle seen edge-on (or NaN).

  const float az = sz * pa[kz];
  const float bz = sz * pb[kz];
  const float cz = sz * pc[kz];
  const float t_scaled = u * az + v * bz + w * cz;
  const float inv_det = 1.0f / det;
  const float t = t_scaled * inv_det;
  if (!(t >= ray.tmin && t <= ray.tmax)) return false;
  hit = TriangleHit{t, v * inv_det, w * inv_det};
  return true;
}

}  // namespace cullkit
