#pragma once
// Bounding volume hierarchy: binned-SAH binary tree over primitive AABBs, with the node volume
// chosen at compile time: Aabb (BvhAabb), Sphere (BvhSphere) or Obb (BvhObb) - the AABB, sphere
// and OBB hierarchies. Every variant also keeps node AABBs for ray traversal. Dynamic scenes:
// refit() after primitives move (O(nodes)), and update() rebuilds when refitting degraded the SAH
// cost past BvhConfig::rebuild_threshold times the cost at build.
//
// Layout: nodes in depth-first preorder in one flat array; an inner node's left child is the
// next node, its right child index is stored; a leaf holds a contiguous range of the primitive
// arrays (ids and bounds in leaf order), so a subtree's primitives are one contiguous range too.
#include <cullkit/scene/obb.hpp>
#include <cullkit/spatial/detail/huge_page_allocator.hpp>
#include <cullkit/spatial/detail/inline_stack.hpp>
#include <cullkit/spatial/detail/ray_box.hpp>
#include <cullkit/spatial/query.hpp>

#include <cstdint>
#include <span>
#include <type_traits>
#include <vector>

namespace cullkit {

/// Build quality and update policy of a BVH.
struct BvhConfig {
  std::uint32_t max_leaf_size{4};  ///< Leaves never hold more (unless max_depth is hit).
  std::uint32_t bins{16};          ///< SAH bins per axis (4..64).
  float traversal_cost{1.0f};      ///< SAH cost of visiting an inner node.
  float intersection_cost{1.0f};   ///< SAH cost of testing one primitive.
  float rebuild_threshold{1.3f};   ///< update() rebuilds when sah_now > threshold * sah_built.
  std::uint32_t max_depth{60};     ///< Depth limit; build() clamps it to BasicBvh::depth_limit
                                   ///< (64), which bounds every traversal stack.
};

/// What update() did.
enum class BvhUpdate : std::uint8_t { refitted, rebuilt };

/// One BVH node (32 bytes). count > 0: leaf with primitives [first, first + count) in leaf order;
/// count == 0: inner node, left child = this + 1, right child = first.
struct BvhNode {
  Aabb box;                ///< Bounds of the subtree's primitives.
  std::uint32_t first{0};  ///< First primitive (leaf) or right child (inner).
  std::uint32_t count{0};  ///< Primitive count (leaf) or 0 (inner).
};

/// A BVH whose nodes carry volume type Volume (Aabb, Sphere or Obb) for frustum queries.
template <class Volume>
class BasicBvh {
  static_assert(std::is_same_v<Volume, Aabb> || std::is_same_v<Volume, Sphere> || std::is_same_v<Volume, Obb>,
                "BVH node volumes are Aabb, Sphere or Obb");

 public:
  /// Deepest tree any configuration builds: build() clamps BvhConfig::max_depth to it (config()
  /// reports the clamped value), so no input, however degenerate, outgrows the traversal stacks.
  static constexpr std::uint32_t depth_limit = 64;
  /// Deepest traversal stack any query needs.
  static constexpr std::size_t stack_capacity = 128;
  // A depth-first walk pops a node and pushes at most its two children, so the stack holds at most
  // one pending sibling per level above the deepest node plus both of that node's children.
  static_assert(stack_capacity >= depth_limit + 1, "BVH traversal stacks must hold a depth_limit-deep walk");

  /// Empty index (every query reports nothing).
  BasicBvh() = default;
  /// Builds over boxes. Throws SpatialBuildError on NaN/Inf/inverted bounds (naming the
  /// primitive) or more than max_index_primitives primitives. Deterministic: the same input gives
  /// the same tree for any TBB thread count.
  [[nodiscard]] static BasicBvh build(std::span<const BoxPrimitive> primitives, const BvhConfig& config = {});
  /// Builds over spheres (each bounded by its box for the hierarchy).
  [[nodiscard]] static BasicBvh build(std::span<const SpherePrimitive> primitives,
                                      const BvhConfig& config = {});
  /// Builds over triangles (id = triangle index); throws on bad indices or NaN/Inf vertices.
  [[nodiscard]] static BasicBvh build(const TriangleMeshView& mesh, const BvhConfig& config = {});

  /// New bounds for every primitive, indexed like the build input (primitive i of the span given
  /// to build()). Refits all node volumes bottom-up; the topology is kept. Returns false (and
  /// changes nothing) when the size differs or a box is invalid.
  [[nodiscard]] bool refit(std::span<const Aabb> bounds_by_input_index);
  /// refit(), then a rebuild from the new bounds when sah_cost() > rebuild_threshold * the cost
  /// right after the last build. Returns what happened; on bad input returns refitted with no change
  /// (check refit() directly to see the failure).
  BvhUpdate update(std::span<const Aabb> bounds_by_input_index);
  /// Rebuilds from the current bounds (same ids).
  void rebuild();

  /// Hierarchical frustum traversal (see FrustumVisitor). QueryScratch is unused (no duplicates).
  template <class V>
  void frustum(V& visitor, QueryScratch& scratch) const;
  /// Ids of primitives whose box overlaps the closed box q.
  template <class S>
  void overlap(const Aabb& q, S&& sink, QueryScratch& scratch) const;
  /// Ids of primitives whose box overlaps the closed ball q.
  template <class S>
  void overlap(const Sphere& q, S&& sink, QueryScratch& scratch) const;
  /// Closest primitive hit (user intersector, see RayIntersector); near child first, pruned by
  /// the best t so far.
  template <class I>
  [[nodiscard]] RayHit closest_hit(const Ray& ray, I&& isect) const;
  /// closest_hit() with the intersector called with the leaf slot i (leaf_ids()[i] is the
  /// primitive) instead of the id, so primitive data stored in leaf order (PreparedTriangles
  /// built with leaf_ids()) is read sequentially per leaf; the result still carries the id.
  template <class I>
  [[nodiscard]] RayHit closest_hit_by_leaf_slot(const Ray& ray, I&& isect) const;
  /// True when any primitive is hit in [tmin, tmax]; stops at the first hit.
  template <class I>
  [[nodiscard]] bool any_hit(const Ray& ray, I&& isect) const;
  /// Nearest-child-first traversal from `eye` (by squared distance to the child volumes' boxes).
  template <class O>
  void front_to_back(const glm::vec3& eye, O& visitor, QueryScratch& scratch) const;

  /// Statistics (SAH cost with the configured costs).
  [[nodiscard]] IndexStats stats() const;
  /// Current SAH cost (changes with refits).
  [[nodiscard]] double sah_cost() const;
  /// SAH cost right after the last build or rebuild.
  [[nodiscard]] double built_sah_cost() const noexcept { return built_sah_; }
  /// Nodes in preorder.
  [[nodiscard]] std::span<const BvhNode> nodes() const noexcept { return nodes_; }
  /// Node volumes (same indexing as nodes()); empty for Aabb, whose volumes are the nodes' own
  /// boxes (BvhNode::box).
  [[nodiscard]] std::span<const Volume> volumes() const noexcept {
    if constexpr (std::is_same_v<Volume, Aabb>) {
      return std::span<const Volume>();
    } else {
      return volumes_;
    }
  }
  /// Primitive ids in leaf order.
  [[nodiscard]] std::span<const PrimitiveId> leaf_ids() const noexcept { return ids_; }
  /// Primitive boxes in leaf order.
  [[nodiscard]] std::span<const Aabb> leaf_bounds() const noexcept { return bounds_; }
  /// Number of primitives.
  [[nodiscard]] std::size_t size() const noexcept { return ids_.size(); }
  /// The configuration used.
  [[nodiscard]] const BvhConfig& config() const noexcept { return config_; }

 private:
  struct Range {
    std::uint32_t begin, end;
  };
  // The per-primitive and per-node arrays are on huge pages: a build fills ~100 MB of fresh memory
  // on a million primitives, and faulting that in 4 KiB pages cost more than the build itself.
  template <class T>
  using Array = std::vector<T, detail::HugePageAllocator<T>>;
  void build_from(Array<Aabb> boxes, Array<PrimitiveId> ids);
  void compute_volumes();
  [[nodiscard]] const Volume& volume(std::uint32_t n) const noexcept {
    if constexpr (std::is_same_v<Volume, Aabb>) {
      return nodes_[n].box;
    } else {
      return volumes_[n];
    }
  }

  BvhConfig config_;
  Array<BvhNode> nodes_;
  Array<Range> ranges_;                 // primitive range of every node's subtree
  Array<Volume> volumes_;               // only for Sphere / Obb
  Array<PrimitiveId> ids_;              // leaf order
  Array<Aabb> bounds_;                  // leaf order
  Array<std::uint32_t> input_of_slot_;  // leaf slot -> build input index
  Array<std::uint32_t> slot_of_input_;  // build input index -> leaf slot
  Array<std::uint32_t> parent_;         // for statistics
  double built_sah_{0.0};
};

/// BVH with AABB nodes.
using Bvh = BasicBvh<Aabb>;
/// BVH with bounding-sphere nodes (cheapest frustum test, loosest fit).
using BvhSphere = BasicBvh<Sphere>;
/// BVH with OBB nodes (tightest fit, costliest test).
using BvhObb = BasicBvh<Obb>;

// ---- query implementations -------------------------------------------------------------------

template <class Volume>
template <class V>
void BasicBvh<Volume>::frustum(V& visitor, QueryScratch&) const {
  static_assert(FrustumVisitor<V, Volume, Aabb>, "visitor must satisfy FrustumVisitor<V, Volume, Aabb>");
  if (nodes_.empty()) return;
  struct Item {
    std::uint32_t node;
    PlaneMask mask;
  };
  detail::InlineStack<Item, stack_capacity> stack;
  stack.push({0u, all_planes});
  while (!stack.empty()) {
    const Item it = stack.pop();
    const BvhNode& node = nodes_[it.node];
    const NodeClassification c = visitor.classify_node(it.node, volume(it.node), it.mask);
    if (c.containment == Containment::outside) continue;
    if (c.containment == Containment::inside) {
      const Range r = ranges_[it.node];
      for (std::uint32_t i = r.begin; i < r.end; ++i) visitor.emit(ids_[i], Containment::inside);
      continue;
    }
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        const NodeClassification pc = visitor.classify_primitive(ids_[i], bounds_[i], c.child_mask);
        if (pc.containment != Containment::outside) visitor.emit(ids_[i], pc.containment);
      }
      continue;
    }
    stack.push({node.first, c.child_mask});
    stack.push({it.node + 1u, c.child_mask});
  }
}

template <class Volume>
template <class S>
void BasicBvh<Volume>::overlap(const Aabb& q, S&& sink, QueryScratch&) const {
  static_assert(PrimitiveSink<S>, "sink must be callable with a PrimitiveId");
  if (nodes_.empty()) return;
  detail::InlineStack<std::uint32_t, stack_capacity> stack;
  stack.push(0u);
  while (!stack.empty()) {
    const std::uint32_t n = stack.pop();
    const BvhNode& node = nodes_[n];
    if (!detail::boxes_overlap(node.box, q)) continue;
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        if (detail::boxes_overlap(bounds_[i], q)) sink(ids_[i]);
      }
      continue;
    }
    stack.push(node.first);
    stack.push(n + 1u);
  }
}

template <class Volume>
template <class S>
void BasicBvh<Volume>::overlap(const Sphere& q, S&& sink, QueryScratch&) const {
  static_assert(PrimitiveSink<S>, "sink must be callable with a PrimitiveId");
  if (nodes_.empty() || !(q.radius >= 0.0f)) return;
  detail::InlineStack<std::uint32_t, stack_capacity> stack;
  stack.push(0u);
  while (!stack.empty()) {
    const std::uint32_t n = stack.pop();
    const BvhNode& node = nodes_[n];
    if (!detail::sphere_box_overlap(q, node.box)) continue;
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        if (detail::sphere_box_overlap(q, bounds_[i])) sink(ids_[i]);
      }
      continue;
    }
    stack.push(node.first);
    stack.push(n + 1u);
  }
}

template <class Volume>
template <class I>
RayHit BasicBvh<Volume>::closest_hit(const Ray& ray, I&& isect) const {
  static_assert(RayIntersector<I>, "intersector must be callable as float(PrimitiveId, const Ray&)");
  return closest_hit_by_leaf_slot(ray,
                                  [&](std::uint32_t slot, const Ray& r) { return isect(ids_[slot], r); });
}

template <class Volume>
template <class I>
RayHit BasicBvh<Volume>::closest_hit_by_leaf_slot(const Ray& ray_in, I&& isect) const {
  static_assert(RayIntersector<I>, "intersector must be callable as float(slot, const Ray&)");
  RayHit best;
  if (nodes_.empty() || !detail::ray_is_traceable(ray_in)) return best;
  Ray ray = ray_in;
  const detail::RayBoxTester tester(ray);
  float t_enter = 0.0f;
  float t_exit = 0.0f;
  if (!tester.hit(nodes_[0].box, ray.tmin, ray.tmax, t_enter, t_exit)) return best;
  struct Item {
    std::uint32_t node;
    float t;
  };
  detail::InlineStack<Item, stack_capacity> stack;
  stack.push({0u, t_enter});
  while (!stack.empty()) {
    const Item it = stack.pop();
    if (it.t > ray.tmax) continue;
    const BvhNode& node = nodes_[it.node];
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        const float t = isect(i, ray);
        if (detail::accepts(ray, t)) {
          ray.tmax = t;
          best.t = t;
          best.id = ids_[i];
        }
      }
      continue;
    }
    const std::uint32_t left = it.node + 1u;
    const std::uint32_t right = node.first;
    float tl0, tl1, tr0, tr1;
    const bool hl = tester.hit(nodes_[left].box, ray.tmin, ray.tmax, tl0, tl1);
    const bool hr = tester.hit(nodes_[right].box, ray.tmin, ray.tmax, tr0, tr1);
    if (hl && hr) {
      if (tl0 <= tr0) {
        stack.push({right, tr0});
        stack.push({left, tl0});
      } else {
        stack.push({left, tl0});
        stack.push({right, tr0});
      }
    } else if (hl) {
      stack.push({left, tl0});
    } else if (hr) {
      stack.push({right, tr0});
    }
  }
  return best;
}

template <class Volume>
template <class I>
bool BasicBvh<Volume>::any_hit(const Ray& ray, I&& isect) const {
  static_assert(RayIntersector<I>, "intersector must be callable as float(PrimitiveId, const Ray&)");
  if (nodes_.empty() || !detail::ray_is_traceable(ray)) return false;
  const detail::RayBoxTester tester(ray);
  detail::InlineStack<std::uint32_t, stack_capacity> stack;
  stack.push(0u);
  float t0, t1;
  while (!stack.empty()) {
    const std::uint32_t n = stack.pop();
    const BvhNode& node = nodes_[n];
    if (!tester.hit(node.box, ray.tmin, ray.tmax, t0, t1)) continue;
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        const float t = isect(ids_[i], ray);
        if (detail::accepts(ray, t)) return true;
      }
      continue;
    }
    stack.push(node.first);
    stack.push(n + 1u);
  }
  return false;
}

template <class Volume>
template <class O>
void BasicBvh<Volume>::front_to_back(const glm::vec3& eye, O& visitor, QueryScratch&) const {
  static_assert(OrderedVisitor<O, Volume>, "visitor must satisfy OrderedVisitor<O, Volume>");
  if (nodes_.empty()) return;
  detail::InlineStack<std::uint32_t, stack_capacity> stack;
  stack.push(0u);
  while (!stack.empty()) {
    const std::uint32_t n = stack.pop();
    const BvhNode& node = nodes_[n];
    if (!visitor.enter(n, volume(n))) continue;
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        if (!visitor.visit(ids_[i])) return;
      }
      continue;
    }
    const std::uint32_t left = n + 1u;
    const std::uint32_t right = node.first;
    if (detail::box_distance_squared(nodes_[left].box, eye) <=
        detail::box_distance_squared(nodes_[right].box, eye)) {
      stack.push(right);
      stack.push(left);
    } else {
      stack.push(left);
      stack.push(right);
    }
  }
}

extern template class BasicBvh<Aabb>;
extern template class BasicBvh<Sphere>;
extern template class BasicBvh<Obb>;

}  // namespace cullkit
