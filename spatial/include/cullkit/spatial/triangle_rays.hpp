#pragma once
// Triangle-level ray queries on any index with the fast path for that index, chosen at compile
// time by prepare_triangles():
//  - a BVH (any BasicBvh) gets a RayBvh: the tree collapsed to 4-wide SoA nodes with the
//    triangles in SoA blocks of four, traced with SSE (ray_bvh.hpp, docs/rays.md);
//  - other indices get PreparedTriangles (the triangles gathered in one 36-byte record each).
// Results equal closest_hit() with TriangleIntersector: the same t bit for bit, and the same
// triangle except on an exact tie (two triangles hit at the same t), where the RayBvh's other
// visiting order may name the other one.
#include <cullkit/spatial/query.hpp>
#include <cullkit/spatial/ray_bvh.hpp>
#include <cullkit/spatial/triangle_intersector.hpp>

#include <utility>

namespace cullkit {

/// True for indices that expose a leaf order and a by-slot closest hit (BasicBvh).
template <class Index>
concept HasLeafSlots = requires(const Index& index, const Ray& ray, PreparedTriangleIntersector& isect) {
  index.leaf_ids();
  index.closest_hit_by_leaf_slot(ray, isect);
};

/// The mesh's triangles laid out for closest_triangle_hit() on `index` (built over `mesh`): a
/// RayBvh for BVHs, PreparedTriangles otherwise. Rebuild it after the index changes.
template <class Index>
[[nodiscard]] auto prepare_triangles(const Index& index, const TriangleMeshView& mesh) {
  if constexpr (HasLeafSlots<Index>) {
    return RayBvh::build(index.nodes(), index.leaf_ids(), mesh);
  } else {
    return PreparedTriangles(mesh);
  }
}

/// The type prepare_triangles() returns for Index.
template <class Index>
using PreparedTrianglesFor =
    decltype(prepare_triangles(std::declval<const Index&>(), std::declval<const TriangleMeshView&>()));

/// Closest triangle hit of `ray` (id = triangle index) with `triangles` laid out for `index`:
/// PreparedTriangles(mesh) for indices without leaf slots, PreparedTriangles(mesh,
/// index.leaf_ids()) for a BVH (its scalar by-slot traversal). Allocates nothing; safe from many
/// threads on a built index.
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

/// Closest triangle hit of `ray` through the RayBvh prepared for `index` (the index itself is
/// not visited: the RayBvh carries the tree). Allocates nothing; safe from many threads.
template <class Index>
[[nodiscard]] RayHit closest_triangle_hit(const Index&, const RayBvh& triangles, const Ray& ray) noexcept {
  return triangles.closest_hit(ray);
}

/// True when `ray` hits any triangle in [tmin, tmax] (occlusion), for indices without leaf slots
/// (`triangles` = PreparedTriangles(mesh), in id order).
template <class Index>
requires(!HasLeafSlots<Index>)
    [[nodiscard]] bool any_triangle_hit(const Index& index, const PreparedTriangles& triangles,
                                        const Ray& ray) {
  PreparedTriangleIntersector isect{&triangles};
  return index.any_hit(ray, isect);
}

/// any_triangle_hit() through the RayBvh prepared for `index`.
template <class Index>
[[nodiscard]] bool any_triangle_hit(const Index&, const RayBvh& triangles, const Ray& ray) noexcept {
  return triangles.any_hit(ray);
}

}  // namespace cullkit
