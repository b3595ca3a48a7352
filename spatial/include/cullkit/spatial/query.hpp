#pragma once
// The one query interface every spatial index (LooseQuadtree, LooseOctree, KdTree, Bsp, Bvh*)
// implements with the same member templates, resolved at compile time: no virtual call per node,
// results go to caller code (visitors, sinks), nothing is allocated per query (fixed-depth inline
// stacks), and const queries on a built index are safe from many threads at once (each thread
// brings its own QueryScratch and visitor).
//
// Every index I offers:
//   void frustum(V& visitor, QueryScratch&) const;          hierarchical classification
//   void overlap(const Aabb& q, Sink&& sink, QueryScratch&) const;    sink(PrimitiveId)
//   void overlap(const Sphere& q, Sink&& sink, QueryScratch&) const;  sink(PrimitiveId)
//   RayHit closest_hit(const Ray& ray, Isect&& isect) const;  isect(PrimitiveId, const Ray&) -> t
//   bool any_hit(const Ray& ray, Isect&& isect) const;
//   void front_to_back(const glm::vec3& eye, O& visitor, QueryScratch&) const;
//   IndexStats stats() const;
// (see SpatialIndex below).
#include <cullkit/scene/aabb.hpp>
#include <cullkit/scene/ray.hpp>
#include <cullkit/scene/sphere.hpp>
#include <cullkit/spatial/index_stats.hpp>
#include <cullkit/spatial/primitive.hpp>
#include <cullkit/spatial/query_scratch.hpp>

#include <glm/glm.hpp>

#include <concepts>
#include <cstdint>
#include <limits>

namespace cullkit {

/// Where a node or primitive lies relative to the query volume (e.g. a frustum).
enum class Containment : std::uint8_t {
  outside,       ///< Entirely outside: the subtree is skipped.
  intersecting,  ///< Partly inside: children (or the leaf's primitives) are tested.
  inside,        ///< Entirely inside: every primitive below is emitted without further tests.
};

/// Bit i set = plane i of the caller's plane set still has to be tested (plane masking: a node
/// fully inside plane i passes that to all its descendants, which skip the test).
using PlaneMask = std::uint32_t;
/// Mask of the root: every plane is tested.
inline constexpr PlaneMask all_planes = 0xffffffffu;

/// Result of classifying one node or primitive.
struct NodeClassification {
  Containment containment{Containment::intersecting};  ///< Where it lies.
  PlaneMask child_mask{all_planes};                    ///< Planes the children still test.
};

/// Index of a node inside its index's flat node array (stable until the next build/update);
/// lets a visitor keep per-node state such as the last rejecting plane (temporal coherency).
using NodeIndex = std::uint32_t;

/// Frustum (or any convex region) visitor. The index calls, top-down:
///  - classify_node(node, node_bounds, parent_mask) for each reached node (root: all_planes);
///    outside prunes, inside emits the whole subtree with emit(id, Containment::inside) and no
///    further classify calls, intersecting descends;
///  - in intersecting leaves, classify_primitive(id, primitive_bounds, node_mask) per primitive,
///    then emit(id, result) unless the result is outside.
/// Each primitive is emitted at most once per query. NodeBounds is the index's node volume
/// (Aabb, or Sphere / Obb for the sphere and OBB BVHs), PrimitiveBounds the input bounds type.
template <class V, class NodeBounds, class PrimitiveBounds>
concept FrustumVisitor = requires(V& v, NodeIndex node, const NodeBounds& nb, const PrimitiveBounds& pb,
                                  PlaneMask mask, PrimitiveId id, Containment c) {
  { v.classify_node(node, nb, mask) } -> std::same_as<NodeClassification>;
  { v.classify_primitive(id, pb, mask) } -> std::same_as<NodeClassification>;
  v.emit(id, c);
};

/// Receives the ids of an overlap query (each id once).
template <class S>
concept PrimitiveSink = std::invocable<S&, PrimitiveId>;

/// Ray-primitive test supplied by the caller: returns the finite hit parameter t in [tmin, tmax]
/// or +infinity (or anything outside that range) for a miss. During closest_hit, ray.tmax is the
/// best t so far, so every accepted call improves on the previous one: a stateful intersector may
/// record extra data (barycentrics) on each accepted hit and the last record is the closest.
template <class I>
concept RayIntersector = requires(I& isect, PrimitiveId id, const Ray& ray) {
  { isect(id, ray) } -> std::convertible_to<float>;
};

/// Closest hit of a ray in an index.
struct RayHit {
  static constexpr PrimitiveId none = 0xffffffffu;  ///< No hit.
  PrimitiveId id{none};                             ///< Primitive hit.
  float t{std::numeric_limits<float>::infinity()};  ///< Ray parameter of the hit.

  /// True when something was hit.
  [[nodiscard]] bool hit() const noexcept { return id != none; }
};

/// Front-to-back traversal visitor. enter(node, node_bounds) -> false skips the subtree (e.g. it
/// is occluded); visit(id) -> false stops the whole traversal. Nodes come nearest-first from the
/// eye: exact cell order for KD-tree, BSP and loose trees (by cell), by entry distance to the
/// child volumes for BVHs (volumes overlap, so primitive order is approximate there). Each
/// primitive is visited at most once.
template <class O, class NodeBounds>
concept OrderedVisitor = requires(O& o, NodeIndex node, const NodeBounds& nb, PrimitiveId id) {
  { o.enter(node, nb) } -> std::convertible_to<bool>;
  { o.visit(id) } -> std::convertible_to<bool>;
};

namespace detail {
struct ProbeFrustumVisitor {
  NodeClassification classify_node(NodeIndex, const Aabb&, PlaneMask) { return {}; }
  NodeClassification classify_primitive(PrimitiveId, const Aabb&, PlaneMask) { return {}; }
  void emit(PrimitiveId, Containment) {}
};
struct ProbeOrderedVisitor {
  bool enter(NodeIndex, const Aabb&) { return true; }
  bool visit(PrimitiveId) { return true; }
};
struct ProbeSink {
  void operator()(PrimitiveId) {}
};
struct ProbeIntersector {
  float operator()(PrimitiveId, const Ray&) { return std::numeric_limits<float>::infinity(); }
};
}  // namespace detail

/// An index with the full query interface (checked with AABB node and primitive bounds).
template <class I>
concept SpatialIndex = requires(const I& index, detail::ProbeFrustumVisitor& fv,
                                detail::ProbeOrderedVisitor& ov, QueryScratch& scratch, const Aabb& box,
                                const Sphere& sphere, const Ray& ray, const glm::vec3& eye) {
  index.frustum(fv, scratch);
  index.overlap(box, detail::ProbeSink{}, scratch);
  index.overlap(sphere, detail::ProbeSink{}, scratch);
  { index.closest_hit(ray, detail::ProbeIntersector{}) } -> std::same_as<RayHit>;
  { index.any_hit(ray, detail::ProbeIntersector{}) } -> std::same_as<bool>;
  index.front_to_back(eye, ov, scratch);
  { index.stats() } -> std::same_as<IndexStats>;
};

}  // namespace cullkit
