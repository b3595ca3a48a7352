#pragma once
// Planes n.x + d = 0. The positive half-space (n.x + d >= 0) is the "inside" or front side.
// Classification of an empty or NaN volume is `straddling`: conservative for culling.
#include <cullkit/scene/aabb.hpp>
#include <cullkit/scene/obb.hpp>
#include <cullkit/scene/sphere.hpp>

#include <glm/glm.hpp>

namespace cullkit {

/// Plane with normal `normal` and offset `d`: points x with dot(normal, x) + d = 0.
struct Plane {
  glm::vec3 normal{0.0f, 0.0f, 1.0f};  ///< Normal (unit length after normalize()).
  float d{0.0f};                       ///< Offset.

  /// Signed distance of p (in units of |normal|; true distance when normalised).
  [[nodiscard]] float distance(const glm::vec3& p) const noexcept { return glm::dot(normal, p) + d; }
};

/// Where a volume lies relative to a plane.
enum class PlaneSide : unsigned char {
  inside,      ///< Entirely in the positive half-space (touching counts as inside).
  outside,     ///< Entirely in the negative half-space, strictly.
  straddling,  ///< Crosses the plane.
};

/// Plane through a point with a normal (normal need not be unit).
[[nodiscard]] Plane plane_from_point_normal(const glm::vec3& point, const glm::vec3& normal) noexcept;
/// Plane through three points, normal (b-a)x(c-a) normalised; counter-clockwise = front.
[[nodiscard]] Plane plane_from_points(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) noexcept;
/// The plane scaled so that |normal| = 1 (a zero normal is returned unchanged).
[[nodiscard]] Plane normalize(const Plane& p) noexcept;
/// Classify a box against a plane (n/p-vertex test, exact): the answer equals classifying its eight
/// corners with distance().
[[nodiscard]] PlaneSide classify(const Plane& plane, const Aabb& box) noexcept;
/// Classify a sphere against a normalised plane: inside when distance(c) >= r, outside when
/// distance(c) < -r, else straddling.
[[nodiscard]] PlaneSide classify(const Plane& plane, const Sphere& sphere) noexcept;
/// Classify an oriented box against a plane (projected radius r = sum_i h_i |n . a_i|, exact up to
/// float rounding): inside when distance(c) - r >= 0, outside when distance(c) + r < 0.
[[nodiscard]] PlaneSide classify(const Plane& plane, const Obb& box) noexcept;

}  // namespace cullkit
