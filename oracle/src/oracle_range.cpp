// The oracle's traceable range (oracle_range.hpp, docs/oracle.md).
#include <cullkit/oracle/oracle_range.hpp>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace cullkit {

namespace {

bool within(const glm::vec3& v, float limit) noexcept {
  // !(x <= limit) also catches NaN.
  return std::abs(v.x) <= limit && std::abs(v.y) <= limit && std::abs(v.z) <= limit;
}

std::string vec_text(const glm::vec3& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%g, %g, %g)", static_cast<double>(v.x), static_cast<double>(v.y),
                static_cast<double>(v.z));
  return buf;
}

}  // namespace

bool oracle_point_in_range(const glm::vec3& p) noexcept {
  return within(p, kOracleMaxCoordinate);
}

bool oracle_ray_in_range(const Ray& ray) noexcept {
  return within(ray.origin, kOracleMaxRayOrigin) && within(ray.direction, kOracleMaxRayDirection) &&
         (ray.direction.x != 0.0f || ray.direction.y != 0.0f || ray.direction.z != 0.0f) &&
         ray.tmin >= 0.0f && ray.tmin <= ray.tmax && !std::isnan(ray.tmax);
}

void require_oracle_rays(std::span<const Ray> rays, const char* what) {
  for (std::size_t i = 0; i < rays.size(); ++i) {
    if (oracle_ray_in_range(rays[i])) continue;
    char limits[128];
    std::snprintf(limits, sizeof limits, "|origin| <= %g, 0 < |direction| <= %g",
                  static_cast<double>(kOracleMaxRayOrigin), static_cast<double>(kOracleMaxRayDirection));
    throw std::out_of_range(std::string(what) + ": ray " + std::to_string(i) + " origin " +
                            vec_text(rays[i].origin) + " direction " + vec_text(rays[i].direction) +
                            " is outside the range the Embree oracle traces (" + limits +
                            ", finite, 0 <= tmin <= tmax; docs/oracle.md)");
  }
}

}  // namespace cullkit
