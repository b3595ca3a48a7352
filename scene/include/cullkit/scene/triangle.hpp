#pragma once
// Triangle primitives and the ray-triangle test every index and the oracle comparisons use.
#include <cullkit/scene/aabb.hpp>
#include <cullkit/scene/ray.hpp>

#include <glm/glm.hpp>

namespace cullkit {

/// Result of a ray-triangle test.
struct TriangleHit {
  float t;  ///< Ray parameter of the hit.
  float u;  ///< Barycentric weight of vertex 1.
  float v;  ///< Barycentric weight of vertex 2.
};

/// Watertight ray-triangle intersection (Woop, Benthin, Wald 2013): two triangles sharing an edge
/// never both miss a ray through that edge. Both faces hit. True when t is in [ray.tmin, ray.tmax].
/// Exact-zero edge functions are recomputed in double (exact products of floats). Degenerate
/// (zero-area or edge-on) triangles, zero or NaN directions: no hit. u, v are b's and c's weights.
[[nodiscard]] bool intersect_triangle(const Ray& ray, const glm::vec3& a, const glm::vec3& b,
                                      const glm::vec3& c, TriangleHit& hit) noexcept;

}  // namespace cullkit
