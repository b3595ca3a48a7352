#pragma once
// Input of every spatial index: primitives with a caller-chosen id and their bounds. Engines hand
// in their own arrays (nothing requires our scene graph); triangles come as positions + indices.
#include <cullkit/scene/aabb.hpp>
#include <cullkit/scene/sphere.hpp>

#include <glm/glm.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <span>

namespace cullkit {

/// Caller-chosen identifier of a primitive; queries report these ids.
using PrimitiveId = std::uint32_t;
/// Largest number of primitives (and of references) an index accepts: ids and node links are
/// 32-bit, the top value is reserved as "none".
inline constexpr std::size_t max_index_primitives = std::numeric_limits<std::uint32_t>::max() - 1u;

/// A primitive bounded by an axis-aligned box (world units).
struct BoxPrimitive {
  PrimitiveId id{0};  ///< Reported by queries.
  Aabb bounds;        ///< Closed box; must be finite with min <= max.
};

/// A primitive bounded by a sphere (world units).
struct SpherePrimitive {
  PrimitiveId id{0};  ///< Reported by queries.
  Sphere bounds;      ///< Finite centre, finite radius >= 0.
};

/// An indexed triangle list (world space): triangle t has vertices indices[3t..3t+2]; its
/// primitive id is t.
struct TriangleMeshView {
  std::span<const glm::vec3> positions;    ///< Vertices.
  std::span<const std::uint32_t> indices;  ///< 3 per triangle, each < positions.size().

  /// Number of triangles.
  [[nodiscard]] std::size_t triangle_count() const noexcept { return indices.size() / 3; }
  /// Vertex k (0..2) of triangle t.
  [[nodiscard]] const glm::vec3& vertex(std::size_t t, int k) const noexcept {
    return positions[indices[3 * t + static_cast<std::size_t>(k)]];
  }
};

/// True when every coordinate is finite (neither NaN nor infinite).
[[nodiscard]] inline bool is_finite(const glm::vec3& p) noexcept {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}
/// True when a box is usable as primitive bounds: finite and min <= max on every axis.
[[nodiscard]] inline bool is_valid_bounds(const Aabb& b) noexcept {
  return is_finite(b.min) && is_finite(b.max) && b.min.x <= b.max.x && b.min.y <= b.max.y &&
         b.min.z <= b.max.z;
}
/// True when a sphere is usable as primitive bounds: finite centre, finite radius >= 0.
[[nodiscard]] inline bool is_valid_bounds(const Sphere& s) noexcept {
  return is_finite(s.center) && std::isfinite(s.radius) && s.radius >= 0.0f;
}
/// Box of a sphere (centre -/+ radius).
[[nodiscard]] inline Aabb box_of(const Sphere& s) noexcept {
  return Aabb{s.center - glm::vec3(s.radius), s.center + glm::vec3(s.radius)};
}

}  // namespace cullkit
