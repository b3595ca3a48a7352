#pragma once
// Triangle-level ray queries on any index with the fast intersector: triangles are gathered
// once per (index, mesh) into PreparedTriangles, in the index's leaf order where it has one (the
// BVH: a leaf's triangles then sit side by side in memory, which on a 1M-triangle mesh lifts the
// closest-hit rate by about a third), else in triangle order. Results equal closest_hit() with
// TriangleIntersector bit for bit.
#include <cullkit/spatial/query.hpp>
#include <cullkit/spatial/triangle_intersector.hpp>

namespace cullkit {

/// True for indices that expose a leaf order and a by-slot closest hit (BasicBvh).
template <class Index>
concept HasLeafSlots = requires(const Index& index, const Ray& ray, PreparedTriangleIntersector& isect) {
  index.leaf_ids();
  index.closest_hit_by_leaf_slot(ray, isect);
};

/// The mesh's triangles laid out for closest_triangle_hit() on `index` (built over `mesh`).
template <class Index>
[[nodiscard]] PreparedTriangles prepare_triangles(const Index& index, const TriangleMeshView& mesh) {
  if constexpr (HasLeafSlots<Index>) {
    return PreparedTriangles(mesh, index.leaf_ids());
  } else {
    return PreparedTriangles(mesh);
  }
}

/// Closest triangle hit of `ray` (id = triangle index); `triangles` from prepare_triangles().
/// Allocates nothing; safe from many threads on a built index.
template <class Index>
[[nodiscard]] RayHit closest_triangle_hit(const Index& index, const PreparedTriangles& triangles,
                                          const Ray& ray) {
  PreparedTriangleIntersector isect{&triangles};
  if constexpr (HasLeafSlots<Index>) {
    return index.closest_hit_by_leaf_slot(ray, isect);
  } else {
    return index.closest_hit(ray, isect);
  }
}

}  // namespace cullkit
