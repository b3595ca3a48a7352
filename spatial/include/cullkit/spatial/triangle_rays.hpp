#pragma once
// Triangle-level ray queries on any index with the fast path for that index, chosen at compile
// time by prepare_triangles():
//  - a BVH (any BasicBvh) gets a RayBvh: the tree collapsed to 4-wide SoA nodes with the
//    triangles in SoA blocks of four, traced with SSE (ray_bvh.hpp, docs/rays.md);
//  - a KdTree gets a RayKdTree: its nodes with each leaf's triangles in SoA blocks of four, in
//    tree order, traced with the same 4-wide triangle test (ray_kd_tree.hpp);
//  - other indices get PreparedTriangles (the triangles gathered in one 36-byte record each).
// Results equal closest_hit() with TriangleIntersector: the same t bit for bit, and the same
// triangle except on an exact tie (two triangles hit at the same t), where the ray layouts take
// the smaller id and the index's own traversal the one it meets first.
#include <cullkit/spatial/kd_tree.hpp>
#include <cullkit/spatial/query.hpp>
#include <cullkit/spatial/ray_batch.hpp>
#include <cullkit/spatial/ray_bvh.hpp>
#include <cullkit/spatial/ray_kd_tree.hpp>
#include <cullkit/spatial/triangle_intersector.hpp>

#include <concepts>
#include <cstdint>
#include <span>
#include <utility>

namespace cullkit {

/// True for indices that expose a leaf order and a by-slot closest hit (BasicBvh).
template <class Index>
concept HasLeafSlots = requires(const Index& index, const Ray& ray, PreparedTriangleIntersector& isect) {
  index.leaf_ids();
  index.closest_hit_by_leaf_slot(ray, isect);
};

/// True for the self-contained ray layouts (RayBvh, RayKdTree): they carry their tree and
/// triangles and answer closest_hit(ray) / any_hit(ray) and their batch forms on their own.
template <class Layout>
concept RayLayout = requires(const Layout& layout, const Ray& ray, std::span<const Ray> rays,
                             std::span<RayHit> hits, std::span<std::uint8_t> occluded, RayBatchMode mode) {
  { layout.closest_hit(ray) } -> std::same_as<RayHit>;
  { layout.any_hit(ray) } -> std::same_as<bool>;
  { layout.closest_hits(rays, hits, mode) } -> std::same_as<bool>;
  { layout.any_hits(rays, occluded, mode) } -> std::same_as<bool>;
};

/// The mesh's triangles laid out for closest_triangle_hit() on `index` (built over `mesh`): a
/// RayBvh for BVHs, a RayKdTree for a KdTree, PreparedTriangles otherwise. Rebuild it after the
/// index changes.
template <class Index>
[[nodiscard]] auto prepare_triangles(const Index& index, const TriangleMeshView& mesh) {
  if constexpr (HasLeafSlots<Index>) {
    return RayBvh::build(index.nodes(), index.leaf_ids(), mesh);
  } else if constexpr (std::same_as<Index, KdTree>) {
    return RayKdTree::build(index, mesh);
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

/// Closest triangle hit of `ray` through the ray layout prepared for `index` (the index itself is
/// not visited: the layout carries the tree). Allocates nothing; safe from many threads.
template <class Index, RayLayout Layout>
[[nodiscard]] RayHit closest_triangle_hit(const Index&, const Layout& triangles, const Ray& ray) noexcept {
  return triangles.closest_hit(ray);
}

/// closest_triangle_hit() of every ray into hits[i]: the layout's batch query (scheduled by
/// `mode`, identical results) for a ray layout, one ray after another for PreparedTriangles.
/// Allocates nothing; false (nothing written) when hits.size() != rays.size().
template <class Index, class Prepared>
[[nodiscard]] bool closest_triangle_hits(const Index& index, const Prepared& triangles,
                                         std::span<const Ray> rays, std::span<RayHit> hits,
                                         RayBatchMode mode = RayBatchMode::automatic) {
  if constexpr (RayLayout<Prepared>) {
    return triangles.closest_hits(rays, hits, mode);
  } else {
    if (hits.size() != rays.size()) return false;
    for (std::size_t i = 0; i < rays.size(); ++i) hits[i] = closest_triangle_hit(index, triangles, rays[i]);
    return true;
  }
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

/// any_triangle_hit() through the ray layout prepared for `index`.
template <class Index, RayLayout Layout>
[[nodiscard]] bool any_triangle_hit(const Index&, const Layout& triangles, const Ray& ray) noexcept {
  return triangles.any_hit(ray);
}

}  // namespace cullkit
