#pragma once
// RayIntersector over a TriangleMeshView: the watertight test of scene/triangle.hpp on triangle
// `id`. Records the barycentrics of the last accepted hit (the closest one after closest_hit).
#include <cullkit/scene/triangle.hpp>
#include <cullkit/spatial/primitive.hpp>

#include <limits>

namespace cullkit {

/// Intersector for triangle-level indices (primitive id = triangle index into `mesh`).
struct TriangleIntersector {
  TriangleMeshView mesh;  ///< The triangles the index was built over.
  TriangleHit last{std::numeric_limits<float>::infinity(), 0.0f, 0.0f};  ///< Last hit found.

  /// Hit parameter of triangle `id`, or +infinity when the ray misses it within [tmin, tmax].
  float operator()(PrimitiveId id, const Ray& ray) noexcept {
    TriangleHit h;
    if (intersect_triangle(ray, mesh.vertex(id, 0), mesh.vertex(id, 1), mesh.vertex(id, 2), h)) {
      last = h;
      return h.t;
    }
    return std::numeric_limits<float>::infinity();
  }
};

}  // namespace cullkit
