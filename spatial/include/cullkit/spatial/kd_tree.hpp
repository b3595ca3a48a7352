#pragma once
// KD-tree with the surface area heuristic: axis-aligned splits chosen by binned SAH over the
// references' extents (O(N log N) build), or at the spatial median as an option. A primitive
// that straddles a split is referenced in both children (so references >= primitives); for
// triangle input the children can instead keep the box of the triangle clipped to their cell
// (split clipping: fewer, tighter references). A primitive that covers the whole cell along the
// split axis (it would land in both children over their whole extent, e.g. a city's ground) stays
// resident at the inner node instead: it is tested when that node is visited, with the same
// per-primitive test as a leaf reference, and the children's content boxes leave it out, so one
// scene-sized primitive no longer makes every content box the whole scene. Ray traversal visits cells front
// to back and stops at the first cell that contains the closest hit so far (early exit). Object queries
// report each primitive once (QueryScratch mailbox).
//
// Layout: 8-byte nodes in depth-first preorder (left child = next node), plus per-node bounds of
// the subtree's primitives (resident and referenced) for frustum/overlap queries, one flat leaf
// reference array and one flat resident array (node n owns [resident_first[n], [n + 1])).
//
// Build: TBB tasks split the recursion above a few thousand references and bin big nodes in
// parallel; the node arrays are byte-identical for any thread count (tested).
#include <cullkit/spatial/detail/inline_stack.hpp>
#include <cullkit/spatial/detail/ray_box.hpp>
#include <cullkit/spatial/query.hpp>

#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace cullkit {

/// How KD-tree splits are chosen.
enum class KdSplit : std::uint8_t {
  sah,     ///< Binned surface area heuristic (default).
  median,  ///< Spatial median of the longest cell axis.
};

/// Build quality of a KD-tree.
struct KdTreeConfig {
  KdSplit split{KdSplit::sah};     ///< Split selection.
  std::uint32_t bins{32};          ///< SAH candidate planes per axis (4..128).
  std::uint32_t max_leaf_size{4};  ///< Median splits stop at this many references.
  std::uint32_t max_depth{0};      ///< Depth limit; 0 = automatic, 4 + bit_width(N) (below).
                                   ///< Never more than KdTree::depth_limit (60).
  float traversal_cost{1.0f};      ///< SAH cost of an inner node.
  float intersection_cost{1.5f};   ///< SAH cost of one reference test (or group, below).
  std::uint32_t leaf_group{1};     ///< References tested at once (1..16): a leaf of m costs
                                   ///< intersection_cost * ceil(m / leaf_group); 4 for RayKdTree.
  bool clip_triangles{false};      ///< Triangle input: clip to the child cells (split clipping).

  /// The configuration for triangle ray queries through a RayKdTree (prepare_triangles()):
  /// split clipping, leaf cost per 4-wide block (leaf_group 4), traversal cost 4 (a node step
  /// that misses the cache costs about two block tests). On the 1M-triangle scene (docs/rays.md)
  /// 2.0 references per triangle and 85 MB of leaves instead of 5.8 and 337 MB with the
  /// defaults, and about 1.7x the rays per second through the same RayKdTree code. Fewer,
  /// larger leaves than the defaults: object queries prefer the defaults.
  [[nodiscard]] static KdTreeConfig for_rays() noexcept {
    KdTreeConfig c;
    c.clip_triangles = true;
    c.traversal_cost = 4.0f;
    c.leaf_group = 4;
    return c;
  }
};

/// One KD node (8 bytes). Inner: `split` plane on `axis()`, left child = this + 1, right child =
/// `payload()`. Leaf (axis() == 3): references [first_ref, first_ref + payload()).
struct KdNode {
  union {
    float split;              ///< Inner: split coordinate.
    std::uint32_t first_ref;  ///< Leaf: first reference.
  };
  std::uint32_t bits{3};  ///< axis in bits 0..1 (3 = leaf), payload in bits 2..31.

  /// Split axis, or 3 for a leaf.
  [[nodiscard]] std::uint32_t axis() const noexcept { return bits & 3u; }
  /// Right child (inner) or reference count (leaf).
  [[nodiscard]] std::uint32_t payload() const noexcept { return bits >> 2; }
  /// True for a leaf.
  [[nodiscard]] bool leaf() const noexcept { return axis() == 3u; }
};

/// SAH KD-tree over boxes or triangles.
class KdTree {
 public:
  /// Traversal stack bound.
  static constexpr std::size_t stack_capacity = 64;
  /// Deepest tree any configuration builds (keeps traversal stacks within stack_capacity).
  static constexpr std::uint32_t depth_limit = 60;
  // A walk pops a node and pushes at most its two children (ray traversal: the far child only):
  // one pending item per level above the deepest node plus the deepest node's children.
  static_assert(stack_capacity >= depth_limit + 1,
                "KD-tree traversal stacks must hold a depth_limit-deep walk");
  /// Depth limit a build over n primitives uses: `requested`, or for 0 the automatic
  /// 4 + bit_width(n) (about 4 + log2 n), both capped at depth_limit. The automatic limit is what
  /// keeps triangle trees lean: depth 40 on the 58.8k-triangle zdm2 gave 20.9 references per
  /// triangle and an 876 ms build for the same ray rate (1.07 against 1.22 Mrays/s) as depth 20
  /// (3.8 references, 75 ms); on 1.04M triangles depth 24 (the automatic one) was fastest (0.26 Mrays/s
  /// against 0.19 at depth 40, built in 3 s instead of 21 s).
  [[nodiscard]] static std::uint32_t resolved_depth(std::uint32_t requested, std::size_t n) noexcept;

  /// Empty tree.
  KdTree() = default;
  /// Builds over boxes. Throws SpatialBuildError on NaN/Inf/inverted bounds or too many
  /// primitives (or references: at most 2^30 nodes and 2^32 - 2 references).
  [[nodiscard]] static KdTree build(std::span<const BoxPrimitive> primitives,
                                    const KdTreeConfig& config = {});
  /// Builds over triangles (id = triangle index); honours config.clip_triangles.
  [[nodiscard]] static KdTree build(const TriangleMeshView& mesh, const KdTreeConfig& config = {});

  /// See FrustumVisitor; node bounds are the bounds of the subtree's primitives (resident ones
  /// are classified with the node's mask, exactly like leaf references).
  template <class V>
  void frustum(V& visitor, QueryScratch& scratch) const;
  /// Primitives whose box overlaps q, each once.
  template <class S>
  void overlap(const Aabb& q, S&& sink, QueryScratch& scratch) const {
    walk([&](const Aabb& b) { return detail::boxes_overlap(b, q); }, sink, scratch);
  }
  /// Primitives whose box overlaps the ball q, each once.
  template <class S>
  void overlap(const Sphere& q, S&& sink, QueryScratch& scratch) const {
    if (!(q.radius >= 0.0f)) return;
    walk([&](const Aabb& b) { return detail::sphere_box_overlap(q, b); }, sink, scratch);
  }
  /// Closest hit: cells front to back, early exit once the best hit lies in the current cell.
  template <class I>
  [[nodiscard]] RayHit closest_hit(const Ray& ray, I&& isect) const {
    return trace<false>(ray, isect);
  }
  /// Any hit in [tmin, tmax].
  template <class I>
  [[nodiscard]] bool any_hit(const Ray& ray, I&& isect) const {
    return trace<true>(ray, isect).hit();
  }
  /// Cells in exact front-to-back order from the eye (near side of every split first).
  template <class O>
  void front_to_back(const glm::vec3& eye, O& visitor, QueryScratch& scratch) const;

  /// Statistics (SAH cost over cell areas with the configured costs).
  [[nodiscard]] IndexStats stats() const;
  /// Nodes in preorder.
  [[nodiscard]] std::span<const KdNode> nodes() const noexcept { return nodes_; }
  /// References (build-input indices) of all leaves.
  [[nodiscard]] std::span<const std::uint32_t> references() const noexcept { return refs_; }
  /// Build-input indices resident at inner nodes (they cover the cell along the split axis).
  [[nodiscard]] std::span<const std::uint32_t> resident() const noexcept { return resident_; }
  /// Per node n, resident()[resident_first()[n] .. resident_first()[n + 1]) (nodes + 1 entries).
  [[nodiscard]] std::span<const std::uint32_t> resident_first() const noexcept { return resident_first_; }
  /// The root cell.
  [[nodiscard]] const Aabb& bounds() const noexcept { return root_box_; }
  /// Primitive id by build-input index (the triangle index for a triangle build).
  [[nodiscard]] std::span<const PrimitiveId> ids() const noexcept { return ids_; }
  /// Number of primitives.
  [[nodiscard]] std::size_t size() const noexcept { return ids_.size(); }

 private:
  friend struct KdBuilder;
  template <bool Any, class I>
  RayHit trace(const Ray& ray, I& isect) const;
  template <class Test, class S>
  void walk(Test&& test, S& sink, QueryScratch& scratch) const;

  KdTreeConfig config_;
  std::vector<KdNode> nodes_;
  std::vector<Aabb> content_;  // per node: bounds of referenced primitives
  std::vector<Aabb> cells_;    // per node: the cell (for stats)
  std::vector<std::uint32_t> depth_;
  std::vector<std::uint32_t> refs_;
  std::vector<std::uint32_t> resident_first_;  // per node + 1: CSR offsets into resident_
  std::vector<std::uint32_t> resident_;        // inner nodes' resident primitives
  std::vector<PrimitiveId> ids_;               // by input index
  std::vector<Aabb> bounds_;                   // by input index
  Aabb root_box_;
};

template <class V>
void KdTree::frustum(V& visitor, QueryScratch& scratch) const {
  static_assert(FrustumVisitor<V, Aabb, Aabb>, "visitor must satisfy FrustumVisitor<V, Aabb, Aabb>");
  if (nodes_.empty()) return;
  scratch.begin(ids_.size());
  struct Item {
    std::uint32_t node;
    PlaneMask mask;
    bool inside;
  };
  detail::InlineStack<Item, stack_capacity * 2> stack;
  stack.push({0u, all_planes, false});
  while (!stack.empty()) {
    const Item it = stack.pop();
    const KdNode& node = nodes_[it.node];
    PlaneMask mask = it.mask;
    bool inside = it.inside;
    if (!inside) {
      const NodeClassification c = visitor.classify_node(it.node, content_[it.node], it.mask);
      if (c.containment == Containment::outside) continue;
      inside = c.containment == Containment::inside;
      mask = c.child_mask;
    }
    auto test = [&](std::uint32_t p) {
      if (!scratch.first_visit(p)) return;
      if (inside) {
        visitor.emit(ids_[p], Containment::inside);
      } else {
        const NodeClassification pc = visitor.classify_primitive(ids_[p], bounds_[p], mask);
        if (pc.containment != Containment::outside) visitor.emit(ids_[p], pc.containment);
      }
    };
    if (node.leaf()) {
      for (std::uint32_t r = node.first_ref; r < node.first_ref + node.payload(); ++r) test(refs_[r]);
      continue;
    }
    for (std::uint32_t r = resident_first_[it.node]; r < resident_first_[it.node + 1]; ++r)
      test(resident_[r]);
    stack.push({node.payload(), mask, inside});
    stack.push({it.node + 1u, mask, inside});
  }
}

template <class Test, class S>
void KdTree::walk(Test&& test, S& sink, QueryScratch& scratch) const {
  static_assert(PrimitiveSink<S>, "sink must be callable with a PrimitiveId");
  if (nodes_.empty()) return;
  scratch.begin(ids_.size());
  detail::InlineStack<std::uint32_t, stack_capacity * 2> stack;
  stack.push(0u);
  while (!stack.empty()) {
    const std::uint32_t n = stack.pop();
    // Prune with content box clipped to the cell: a primitive overlapping the query at x is
    // referenced by the leaf whose closed cell holds x or resident at one of its ancestors, so
    // only cell parts matter (tighter than the content box where big primitives are
    // referenced).
    const Aabb& c = content_[n];
    const Aabb& cell = cells_[n];
    const Aabb clipped{glm::max(c.min, cell.min), glm::min(c.max, cell.max)};
    if (!(clipped.min.x <= clipped.max.x && clipped.min.y <= clipped.max.y &&
          clipped.min.z <= clipped.max.z) ||
        !test(clipped)) {
      continue;
    }
    const KdNode& node = nodes_[n];
    if (node.leaf()) {
      for (std::uint32_t r = node.first_ref; r < node.first_ref + node.payload(); ++r) {
        const std::uint32_t p = refs_[r];
        if (test(bounds_[p]) && scratch.first_visit(p)) sink(ids_[p]);
      }
      continue;
    }
    for (std::uint32_t r = resident_first_[n]; r < resident_first_[n + 1]; ++r) {
      const std::uint32_t p = resident_[r];
      if (test(bounds_[p]) && scratch.first_visit(p)) sink(ids_[p]);
    }
    stack.push(node.payload());
    stack.push(n + 1u);
  }
}

template <bool Any, class I>
RayHit KdTree::trace(const Ray& ray_in, I& isect) const {
  static_assert(RayIntersector<I>, "intersector must be callable as float(PrimitiveId, const Ray&)");
  RayHit best;
  if (nodes_.empty() || !detail::ray_is_traceable(ray_in)) return best;
  Ray ray = ray_in;
  const detail::RayBoxTester tester(ray);
  float t_enter, t_exit;
  if (!tester.hit(root_box_, ray.tmin, ray.tmax, t_enter, t_exit)) return best;
  struct Item {
    std::uint32_t node;
    float t0, t1;
  };
  detail::InlineStack<Item, stack_capacity> stack;
  std::uint32_t n = 0;
  float t0 = t_enter;
  float t1 = t_exit;
  // Tests build-input index p; true when an any-hit query may stop.
  auto test = [&](std::uint32_t p) {
    const float t = isect(ids_[p], ray);
    if (detail::accepts(ray, t)) {
      ray.tmax = t;
      best = RayHit{ids_[p], t};
      return Any;
    }
    return false;
  };
  for (;;) {
    const KdNode* node = &nodes_[n];
    while (!node->leaf()) {
      // Resident primitives: a hit point of one lies in a cell below this node, so testing it
      // here (before any of those cells) keeps the early exit below exact.
      for (std::uint32_t r = resident_first_[n]; r < resident_first_[n + 1]; ++r) {
        if (test(resident_[r])) return best;
      }
      const std::uint32_t a = node->axis();
      const float o = ray.origin[static_cast<int>(a)];
      const float d = ray.direction[static_cast<int>(a)];
      const bool left_first = o < node->split || (o == node->split && d <= 0.0f);
      const std::uint32_t near_child = left_first ? n + 1u : node->payload();
      const std::uint32_t far_child = left_first ? node->payload() : n + 1u;
      if (d == 0.0f) {  // parallel to the plane: only the side the ray runs in
        n = near_child;
      } else {
        const float ts = (node->split - o) * tester.inv[static_cast<int>(a)];
        if (!(ts > 0.0f) || ts > t1) {  // plane behind the origin (or NaN): near side only
          n = near_child;
        } else if (ts < t0) {
          n = far_child;
        } else {
          stack.push({far_child, ts, t1});
          n = near_child;
          t1 = ts;
        }
      }
      node = &nodes_[n];
    }
    for (std::uint32_t r = node->first_ref; r < node->first_ref + node->payload(); ++r) {
      if (test(refs_[r])) return best;
    }
    // Early exit: the best hit lies before this cell's exit, so no later cell can beat it
    // (a small margin covers rounding of the split parameters).
    if (best.hit() && best.t <= t1 * (1.0f - 4.0f * std::numeric_limits<float>::epsilon())) return best;
    for (;;) {
      if (stack.empty()) return best;
      const Item it = stack.pop();
      if (it.t0 > ray.tmax) continue;
      n = it.node;
      t0 = it.t0;
      t1 = it.t1;
      break;
    }
  }
}

template <class O>
void KdTree::front_to_back(const glm::vec3& eye, O& visitor, QueryScratch& scratch) const {
  static_assert(OrderedVisitor<O, Aabb>, "visitor must satisfy OrderedVisitor<O, Aabb>");
  if (nodes_.empty()) return;
  scratch.begin(ids_.size());
  detail::InlineStack<std::uint32_t, stack_capacity * 2> stack;
  stack.push(0u);
  while (!stack.empty()) {
    const std::uint32_t n = stack.pop();
    if (!visitor.enter(n, content_[n])) continue;
    const KdNode& node = nodes_[n];
    if (node.leaf()) {
      for (std::uint32_t r = node.first_ref; r < node.first_ref + node.payload(); ++r) {
        const std::uint32_t p = refs_[r];
        if (scratch.first_visit(p) && !visitor.visit(ids_[p])) return;
      }
      continue;
    }
    // Resident primitives span both children along the split: first occurrence is here.
    for (std::uint32_t r = resident_first_[n]; r < resident_first_[n + 1]; ++r) {
      const std::uint32_t p = resident_[r];
      if (scratch.first_visit(p) && !visitor.visit(ids_[p])) return;
    }
    const bool left_near = eye[static_cast<int>(node.axis())] < node.split;
    stack.push(left_near ? node.payload() : n + 1u);
    stack.push(left_near ? n + 1u : node.payload());
  }
}

}  // namespace cullkit
