#pragma once
// Binary space partitioning tree with arbitrary split planes chosen by a cost heuristic among
// candidates: the planes of sampled triangles (geometry BSP, build from a TriangleMeshView) or
// object-separating planes (object BSP, build from boxes: faces of sampled boxes and bisector
// planes between sampled box centres), plus the three axis planes through the median of the
// sampled centres (compact cells for rays). Cost of a candidate = split_weight * straddling
// primitives + balance_weight * |front - back|. Primitives lying in a node's plane (within
// epsilon) stay at that node; so do straddling ones that span at least half of the node's
// content along the plane normal (a scene-sized ground: splitting it only duplicates it and
// widens every content box below); other straddling ones are referenced on both sides (not cut).
// Each subtree gets a share of the reference budget (max_reference_factor x primitives) in
// proportion to its references and stops splitting where its share is spent.
//
// Queries: exact back-to-front / front-to-back order from any eye point (the painter's order: at
// every node the far side, then the node's own primitives, then the near side; a primitive that
// some plane straddles is reported once, at its first occurrence, so the order is exact for
// every primitive that no plane straddles (straddled() is false) and that shares no leaf with
// another (inside a leaf: storage order); split mode below is exact for all), point location
// (the leaf cell holding a point), ray traversal front to back with early exit, and the common
// frustum/overlap queries (a node's own primitives are tested when the node is visited, with the
// same per-primitive test as leaf references).
//
// Build: TBB evaluates the candidates of big nodes in parallel and builds the two subtrees of
// big nodes as separate tasks; the node arrays are byte-identical for any thread count (tested).
//
// Split mode (BspConfig::split_triangles, geometry BSP only): a triangle that a split plane
// straddles is cut by the plane (Sutherland-Hodgman in the plane-relative coordinates, the convex
// pieces fan-triangulated) and each fragment goes to its side; nothing is referenced twice and
// nothing straddling stays at a node. Splitting continues until every leaf holds at most one
// fragment, only fragments in one plane, or a convex set (every fragment behind, or every one in
// front of, each other's plane: emitted one facing class first, decided from the eye), so
// back_to_front_fragments() / front_to_back_fragments()
// are exact from any eye for every fragment (up to the plane epsilon: a vertex within epsilon of
// a plane counts as on it). A depth or budget limit that stops this early is reported by
// order_exact() and the per-fragment BspFragment::exact flag. The primitive-level queries keep
// working (references name source triangles; each source is reported once, at its first
// fragment).
#include <cullkit/scene/plane.hpp>
#include <cullkit/spatial/bsp_fragment.hpp>
#include <cullkit/spatial/detail/inline_stack.hpp>
#include <cullkit/spatial/detail/ray_box.hpp>
#include <cullkit/spatial/query.hpp>

#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace cullkit {

/// Build quality of a BSP.
struct BspConfig {
  std::uint32_t candidates{24};      ///< Candidate planes evaluated per node.
  float split_weight{6.0f};          ///< Cost per straddling primitive.
  float balance_weight{1.0f};        ///< Cost per unit of |front - back|.
  std::uint32_t max_leaf_size{4};    ///< Leaves hold at most this many (unless stuck); inside
                                     ///< a leaf the order is storage order, so use 1 for an
                                     ///< exact painter's order. Not used in split mode.
  std::uint32_t max_depth{48};       ///< Depth limit; build() clamps it to Bsp::depth_limit
                                     ///< (64), which bounds every traversal stack.
  float coplanar_epsilon{1e-5f};     ///< Plane thickness, relative to the scene diagonal.
  float max_reference_factor{4.0f};  ///< Reference budget: this x primitives, shared by subtrees
                                     ///< (split mode: fragments, this x triangles).
  bool split_triangles{false};       ///< Geometry BSP: cut straddling triangles into fragments for
                                     ///< an exact painter's order (ignored by the object BSP).
};

/// A BSP node. Inner: plane n.(x - origin) + d = 0 (front = positive side; origin = the centre of
/// the input bounds, so planes stay precise far from the world origin), children, and the primitives
/// lying in the plane or kept at the node as straddlers as references [first, first + count). Leaf: front ==
/// back == none, references [first, first + count). Split mode: reference r is fragment r
/// (fragments()[r]) and references()[r] its source triangle; each fragment belongs to one node.
struct BspNode {
  static constexpr std::uint32_t none = 0xffffffffu;  ///< No child.
  Plane plane;                                        ///< Split plane (unit normal).
  std::uint32_t front{none};                          ///< Front child.
  std::uint32_t back{none};                           ///< Back child.
  std::uint32_t first{0};                             ///< First reference.
  std::uint32_t count{0};                             ///< References (coplanar ones for inner nodes).

  /// True for a leaf.
  [[nodiscard]] bool leaf() const noexcept { return front == none; }
};

/// BSP tree over triangles (geometry BSP) or boxes (object BSP).
class Bsp {
 public:
  /// Deepest tree any configuration builds, plain or split mode: build() clamps
  /// BspConfig::max_depth to it, so no input, however degenerate, outgrows the traversal stacks.
  static constexpr std::uint32_t depth_limit = 64;
  /// Traversal stack bound.
  static constexpr std::size_t stack_capacity = 3 * 64;
  // The painter's walk pops a node and pushes three items (far child, the node's own references,
  // near child): at most two pending per level above the deepest node plus those three.
  static_assert(stack_capacity >= 2 * depth_limit + 1,
                "BSP traversal stacks must hold a depth_limit-deep walk");

  /// Empty tree.
  Bsp() = default;
  /// Object BSP over boxes; throws SpatialBuildError on bad bounds or counts.
  [[nodiscard]] static Bsp build(std::span<const BoxPrimitive> primitives, const BspConfig& config = {});
  /// Geometry BSP over triangles (id = triangle index); throws SpatialBuildError on bad input.
  /// With config.split_triangles, zero-area triangles (and cut pieces whose doubled area is
  /// within float rounding of zero) are skipped: they get no fragment and no reference; a NaN,
  /// infinite or negative coplanar_epsilon throws.
  [[nodiscard]] static Bsp build(const TriangleMeshView& mesh, const BspConfig& config = {});

  /// Leaf cell containing p (front side when p is on a plane); BspNode::none for an empty tree.
  [[nodiscard]] NodeIndex locate(const glm::vec3& p) const noexcept;
  /// Back-to-front (painter's) order from `eye`: fn(PrimitiveId) -> bool (false stops).
  template <class F>
  void back_to_front(const glm::vec3& eye, F&& fn, QueryScratch& scratch) const {
    ordered<true>(eye, fn, scratch);
  }
  /// Front-to-back order from `eye` with the OrderedVisitor interface (enter() may prune).
  template <class O>
  void front_to_back(const glm::vec3& eye, O& visitor, QueryScratch& scratch) const;
  /// Split mode: every fragment back to front from `eye`, fn(fragment index) -> bool (false
  /// stops); exact for fragments with BspFragment::exact. No scratch, no allocation.
  template <class F>
  void back_to_front_fragments(const glm::vec3& eye, F&& fn) const {
    ordered_fragments<true>(eye, fn);
  }
  /// Split mode: every fragment front to back from `eye`, fn(fragment index) -> bool (false stops).
  template <class F>
  void front_to_back_fragments(const glm::vec3& eye, F&& fn) const {
    ordered_fragments<false>(eye, fn);
  }

  /// See FrustumVisitor; node bounds are the bounds of the subtree's primitives.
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
  /// Closest hit, front to back along the ray with early exit.
  template <class I>
  [[nodiscard]] RayHit closest_hit(const Ray& ray, I&& isect) const {
    return trace<false>(ray, isect);
  }
  /// Any hit in [tmin, tmax].
  template <class I>
  [[nodiscard]] bool any_hit(const Ray& ray, I&& isect) const {
    return trace<true>(ray, isect).hit();
  }

  /// Statistics (SAH cost over the subtree content boxes).
  [[nodiscard]] IndexStats stats() const;
  /// Nodes (root first).
  [[nodiscard]] std::span<const BspNode> nodes() const noexcept { return nodes_; }
  /// Number of primitives.
  [[nodiscard]] std::size_t size() const noexcept { return ids_.size(); }
  /// Point the node planes are relative to (plane.distance(x - origin())).
  [[nodiscard]] const glm::vec3& origin() const noexcept { return origin_; }
  /// Number of references of primitive `input_index` (leaf and node-own references).
  [[nodiscard]] std::uint32_t reference_count(std::uint32_t input_index) const noexcept {
    return ref_count_[input_index];
  }
  /// True when some split plane straddles primitive `input_index` (referenced on both sides or
  /// kept at the straddling node): the painter's order is exact only for the others. Split
  /// mode: true when the triangle was cut into several fragments.
  [[nodiscard]] bool straddled(std::uint32_t input_index) const noexcept {
    return straddled_[input_index] != 0;
  }
  /// References (build-input indices); node n owns [nodes()[n].first, + nodes()[n].count).
  [[nodiscard]] std::span<const std::uint32_t> references() const noexcept { return refs_; }
  /// Split mode: the fragments, parallel to references() (empty otherwise).
  [[nodiscard]] std::span<const BspFragment> fragments() const noexcept { return fragments_; }
  /// True when built with split_triangles.
  [[nodiscard]] bool splits_triangles() const noexcept { return split_; }
  /// Split mode: true when every fragment has BspFragment::exact (no limit stopped splitting a
  /// leaf with non-coplanar fragments). False for a non-split BSP (its order is exact only for
  /// primitives with !straddled(i)).
  [[nodiscard]] bool order_exact() const noexcept { return split_ && inexact_fragments_ == 0; }
  /// Split mode: number of fragments without BspFragment::exact.
  [[nodiscard]] std::size_t inexact_fragments() const noexcept { return inexact_fragments_; }

 private:
  friend struct BspBuilder;
  friend struct BspFragmentBuilder;
  friend struct BspChunkStitch;
  // Order of the fragments inside a split-mode node (leaf_order_).
  static constexpr std::uint8_t leaf_storage_order = 0;   // one, coplanar, or inexact
  static constexpr std::uint8_t leaf_convex_outward = 1;  // facing away from the eye first (back to front)
  static constexpr std::uint8_t leaf_convex_inward = 2;   // facing the eye first (back to front)
  // The painter's walk every ordered query shares: at each node the far side from the eye (far =
  // behind for back to front), then the node's own references, then the near side.
  // enter(node) -> bool prunes a subtree before its first visit; own(node) -> bool emits a
  // node's own references (false stops the walk).
  template <bool BackToFront, class Enter, class Own>
  void painter_walk(const glm::vec3& eye, Enter&& enter, Own&& own) const;
  // Node n's own references not emitted before: emit(PrimitiveId) -> bool; false when it stopped.
  template <class E>
  bool emit_own(std::uint32_t n, QueryScratch& scratch, E&& emit) const {
    const BspNode& node = nodes_[n];
    for (std::uint32_t r = node.first; r < node.first + node.count; ++r) {
      const std::uint32_t p = refs_[r];
      if (scratch.first_visit(p) && !emit(ids_[p])) return false;
    }
    return true;
  }
  template <bool BackToFront, class F>
  void ordered(const glm::vec3& eye, F& fn, QueryScratch& scratch) const;
  template <bool BackToFront, class F>
  void ordered_fragments(const glm::vec3& eye, F& fn) const;
  template <bool Any, class I>
  RayHit trace(const Ray& ray, I& isect) const;
  template <class Test, class S>
  void walk(Test&& test, S& sink, QueryScratch& scratch) const;

  BspConfig config_;
  glm::vec3 origin_{0.0f};   // planes are stored relative to this point (precision far from 0)
  float plane_slack_{0.0f};  // rays parallel to a plane closer than this visit both sides
  std::vector<BspNode> nodes_;
  std::vector<Aabb> content_;
  std::vector<std::uint32_t> depth_;
  std::vector<std::uint32_t> refs_;
  std::vector<std::uint32_t> ref_count_;
  std::vector<std::uint8_t> straddled_;
  std::vector<PrimitiveId> ids_;
  std::vector<Aabb> bounds_;
  std::vector<BspFragment> fragments_;    // split mode: parallel to refs_
  std::vector<std::uint8_t> leaf_order_;  // split mode: per node, leaf_* above
  std::vector<Plane> source_planes_;      // split mode: per triangle, relative to origin_
  std::size_t inexact_fragments_{0};
  bool split_{false};
};

template <bool BackToFront, class Enter, class Own>
void Bsp::painter_walk(const glm::vec3& eye, Enter&& enter, Own&& own) const {
  struct Item {
    std::uint32_t node;
    bool own_only;  // emit this node's own references only
  };
  detail::InlineStack<Item, stack_capacity> stack;
  stack.push({0u, false});
  while (!stack.empty()) {
    const Item it = stack.pop();
    const BspNode& node = nodes_[it.node];
    if (!it.own_only && !enter(it.node)) continue;
    if (it.own_only || node.leaf()) {
      if (!own(it.node)) return;
      continue;
    }
    const bool eye_front = node.plane.distance(eye - origin_) >= 0.0f;
    const std::uint32_t first = (eye_front == BackToFront) ? node.back : node.front;
    const std::uint32_t second = (eye_front == BackToFront) ? node.front : node.back;
    stack.push({second, false});
    stack.push({it.node, true});
    stack.push({first, false});
  }
}

template <bool BackToFront, class F>
void Bsp::ordered_fragments(const glm::vec3& eye, F& fn) const {
  if (fragments_.empty()) return;
  painter_walk<BackToFront>(
      eye, [](std::uint32_t) { return true; },
      [&](std::uint32_t n) {
        const BspNode& node = nodes_[n];
        const std::uint8_t order = leaf_order_[n];
        if (order == leaf_storage_order) {
          for (std::uint32_t r = node.first; r < node.first + node.count; ++r) {
            if (!fn(r)) return false;
          }
          return true;
        }
        // Convex leaf: one facing class, then the other (see BspFragmentBuilder).
        const glm::vec3 local = eye - origin_;
        const bool facing_first = (order == leaf_convex_inward) == BackToFront;
        for (int pass = 0; pass < 2; ++pass) {
          const bool facing = pass == 0 ? facing_first : !facing_first;
          for (std::uint32_t r = node.first; r < node.first + node.count; ++r) {
            if ((source_planes_[refs_[r]].distance(local) >= 0.0f) == facing && !fn(r)) return false;
          }
        }
        return true;
      });
}

template <bool BackToFront, class F>
void Bsp::ordered(const glm::vec3& eye, F& fn, QueryScratch& scratch) const {
  if (nodes_.empty()) return;
  scratch.begin(ids_.size());
  painter_walk<BackToFront>(
      eye, [](std::uint32_t) { return true; }, [&](std::uint32_t n) { return emit_own(n, scratch, fn); });
}

template <class O>
void Bsp::front_to_back(const glm::vec3& eye, O& visitor, QueryScratch& scratch) const {
  static_assert(OrderedVisitor<O, Aabb>, "visitor must satisfy OrderedVisitor<O, Aabb>");
  if (nodes_.empty()) return;
  scratch.begin(ids_.size());
  painter_walk<false>(
      eye, [&](std::uint32_t n) { return visitor.enter(n, content_[n]); },
      [&](std::uint32_t n) {
        return emit_own(n, scratch, [&](PrimitiveId id) { return visitor.visit(id); });
      });
}

template <class V>
void Bsp::frustum(V& visitor, QueryScratch& scratch) const {
  static_assert(FrustumVisitor<V, Aabb, Aabb>, "visitor must satisfy FrustumVisitor<V, Aabb, Aabb>");
  if (nodes_.empty()) return;
  scratch.begin(ids_.size());
  struct Item {
    std::uint32_t node;
    PlaneMask mask;
    bool inside;
  };
  detail::InlineStack<Item, stack_capacity> stack;
  stack.push({0u, all_planes, false});
  while (!stack.empty()) {
    const Item it = stack.pop();
    const BspNode& node = nodes_[it.node];
    PlaneMask mask = it.mask;
    bool inside = it.inside;
    if (!inside) {
      const NodeClassification c = visitor.classify_node(it.node, content_[it.node], it.mask);
      if (c.containment == Containment::outside) continue;
      inside = c.containment == Containment::inside;
      mask = c.child_mask;
    }
    for (std::uint32_t r = node.first; r < node.first + node.count; ++r) {
      const std::uint32_t p = refs_[r];
      if (!scratch.first_visit(p)) continue;
      if (inside) {
        visitor.emit(ids_[p], Containment::inside);
      } else {
        const NodeClassification pc = visitor.classify_primitive(ids_[p], bounds_[p], mask);
        if (pc.containment != Containment::outside) visitor.emit(ids_[p], pc.containment);
      }
    }
    if (!node.leaf()) {
      stack.push({node.back, mask, inside});
      stack.push({node.front, mask, inside});
    }
  }
}

template <class Test, class S>
void Bsp::walk(Test&& test, S& sink, QueryScratch& scratch) const {
  static_assert(PrimitiveSink<S>, "sink must be callable with a PrimitiveId");
  if (nodes_.empty()) return;
  scratch.begin(ids_.size());
  detail::InlineStack<std::uint32_t, stack_capacity> stack;
  stack.push(0u);
  while (!stack.empty()) {
    const std::uint32_t n = stack.pop();
    if (!test(content_[n])) continue;
    const BspNode& node = nodes_[n];
    for (std::uint32_t r = node.first; r < node.first + node.count; ++r) {
      const std::uint32_t p = refs_[r];
      if (test(bounds_[p]) && scratch.first_visit(p)) sink(ids_[p]);
    }
    if (!node.leaf()) {
      stack.push(node.back);
      stack.push(node.front);
    }
  }
}

template <bool Any, class I>
RayHit Bsp::trace(const Ray& ray_in, I& isect) const {
  static_assert(RayIntersector<I>, "intersector must be callable as float(PrimitiveId, const Ray&)");
  RayHit best;
  if (nodes_.empty() || !detail::ray_is_traceable(ray_in)) return best;
  Ray ray = ray_in;
  const detail::RayBoxTester tester(ray);
  float t_enter, t_exit;
  if (!tester.hit(content_[0], ray.tmin, ray.tmax, t_enter, t_exit)) return best;
  struct Item {
    std::uint32_t node;
    float t0, t1;
  };
  detail::InlineStack<Item, stack_capacity> stack;
  stack.push({0u, t_enter, t_exit});
  auto test_refs = [&](const BspNode& node) {
    for (std::uint32_t r = node.first; r < node.first + node.count; ++r) {
      const std::uint32_t p = refs_[r];
      const float t = isect(ids_[p], ray);
      if (detail::accepts(ray, t)) {
        ray.tmax = t;
        best = RayHit{ids_[p], t};
        if constexpr (Any) return true;
      }
    }
    return false;
  };
  while (!stack.empty()) {
    Item it = stack.pop();
    if (it.t0 > ray.tmax) continue;
    std::uint32_t n = it.node;
    float t0 = it.t0;
    float t1 = it.t1;
    for (;;) {
      const BspNode& node = nodes_[n];
      if (test_refs(node)) return best;
      if (node.leaf()) break;
      const float d0 = node.plane.distance(ray.origin - origin_);
      const float dd = glm::dot(node.plane.normal, ray.direction);
      const bool front_first = d0 > 0.0f || (d0 == 0.0f && dd >= 0.0f);
      const std::uint32_t near_child = front_first ? node.front : node.back;
      const std::uint32_t far_child = front_first ? node.back : node.front;
      const float ts = dd != 0.0f ? -d0 / dd : -1.0f;
      if (dd == 0.0f && std::abs(d0) <= plane_slack_) {
        // Running in the plane (within rounding): a primitive that only touches the plane from
        // the other side can still be hit, so both sides over the whole interval.
        stack.push({far_child, t0, t1});
        n = near_child;
      } else if (!(ts > 0.0f) || ts > t1) {
        n = near_child;
      } else if (ts < t0) {
        n = far_child;
      } else {
        stack.push({far_child, ts, t1});
        n = near_child;
        t1 = ts;
      }
    }
    // Early exit happens at the pop above: a far side whose entry lies beyond the best hit is
    // skipped. (No return here: a ray running in a plane has both sides pending over one interval.)
  }
  return best;
}

}  // namespace cullkit
