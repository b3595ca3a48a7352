#pragma once
// The coordinates the Embree oracle can trace (docs/oracle.md, "Range"). Embree 3 asserts
// (kernels/common/ray.h, RayK::valid()) that every ray origin and direction component is finite
// and at most FLT_LARGE = 1.844e18 in magnitude, and its triangle meshes require vertices in the
// same range; past that a debug assertion aborts the process and a release build traces NaN rays
// that hit nothing. Well inside it, float precision already fails: a cube scaled to 1e13 makes
// Embree miss hits that cullkit's double-checked answer finds. So the oracle refuses, with an
// exception naming the first offending vertex or ray, anything beyond the limits below (a
// factor 10 under the first observed misses), instead of aborting or passing vacuously.
#include <cullkit/scene/ray.hpp>

#include <glm/glm.hpp>

#include <span>

namespace cullkit {

/// Largest |coordinate| of a world-space vertex the oracle traces.
inline constexpr float kOracleMaxCoordinate = 1e12f;
/// Largest |coordinate| of a ray origin: 10x the vertex limit, so that the eyes and ray origins
/// the checks place around a scene at the vertex limit (outside its box) stay traceable.
inline constexpr float kOracleMaxRayOrigin = 1e13f;
/// Largest |component| of a ray direction (not normalised; only its ratios matter).
inline constexpr float kOracleMaxRayDirection = 1e15f;

/// True when the point is finite and every |coordinate| <= kOracleMaxCoordinate.
[[nodiscard]] bool oracle_point_in_range(const glm::vec3& p) noexcept;
/// True when Embree can trace the ray exactly as given: finite origin within kOracleMaxRayOrigin,
/// finite non-zero direction within kOracleMaxRayDirection, 0 <= tmin <= tmax (tmax may be +inf).
[[nodiscard]] bool oracle_ray_in_range(const Ray& ray) noexcept;
/// Throws std::out_of_range naming the first ray (index, origin, direction) outside the
/// oracle's range; `what` names the caller in the message.
void require_oracle_rays(std::span<const Ray> rays, const char* what);

}  // namespace cullkit
