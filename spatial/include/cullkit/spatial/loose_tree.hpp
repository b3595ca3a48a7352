#pragma once
// Loose quadtree (Dim = 2, over the ground plane x/z; y is up) and loose octree (Dim = 3): cells
// halve per level, each cell's loose box is the cell scaled by `looseness` about its centre
// (2 by default, Ulrich 2000), so an object whose size is at most (looseness - 1) times the cell
// edge fits in the cell that holds its centre: insert, remove and move touch one root-to-node
// path, O(depth). An object lives at the depth its size calls for (d = the deepest level with
// size <= (looseness - 1) * cell edge, capped by max_depth) when leaf_capacity = 0; with
// leaf_capacity > 0 cells are subdivided lazily, once they hold leaf_capacity objects, so an
// object may stay shallower than its size depth while its region is sparse (never deeper). Objects whose
// box does not fit the root loose box are kept in an overflow list tested on every query.
//
// Storage is flat: nodes in one array (children allocated 2^Dim at a time), objects in
// structure-of-arrays with intrusive per-node lists; handles are object slots (stable until
// removed; build() returns handle i for input i). When the last object below a node's children
// leaves, the children's subtree is released: its 2^Dim-node blocks go on a free list that later
// splits reuse, so a scene whose objects wander keeps a node count bounded by where objects are
// now rather than by everywhere they have been, and the node array stops growing after warm-up.
// A released node index may come back for a different cell: visitors must not keep per-node
// state across updates.
// Queries are const and thread-safe; updates are not (one writer, no concurrent readers).
#include <cullkit/spatial/build_error.hpp>
#include <cullkit/spatial/detail/inline_stack.hpp>
#include <cullkit/spatial/detail/ray_box.hpp>
#include <cullkit/spatial/query.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace cullkit {

/// Shape of a loose tree.
struct LooseTreeConfig {
  Aabb world;                      ///< Root cell (made a cube/square on the tree axes); empty =
                                   ///< the bounds of build()'s primitives.
  float looseness{2.0f};           ///< Loose box = cell scaled by this (>= 1; 1 = classic tree).
  std::uint32_t max_depth{10};     ///< Deepest level (root = 0), at most 20.
  std::uint32_t leaf_capacity{8};  ///< Objects a cell holds before it is subdivided; 0 = eager:
                                   ///< every object goes straight to its size depth.
};

/// Outcome of an update of a dynamic index (hot path: a status, not an exception).
enum class UpdateStatus : std::uint8_t {
  ok,              ///< Done.
  invalid_bounds,  ///< NaN/Inf or inverted box: nothing changed.
  invalid_handle,  ///< Handle not alive: nothing changed.
  full,            ///< More than max_index_primitives objects: nothing changed.
};

/// Slot of an object in a dynamic index.
using ObjectHandle = std::uint32_t;

/// Loose 2^Dim-tree (Dim = 2: quadtree over x/z, Dim = 3: octree).
template <int Dim>
class LooseTree {
  static_assert(Dim == 2 || Dim == 3, "loose trees are quadtrees or octrees");

 public:
  /// Children per node.
  static constexpr std::uint32_t arity = 1u << Dim;
  /// Hard depth limit (sizes the inline traversal stacks).
  static constexpr std::uint32_t depth_limit = 20;
  /// No node / object.
  static constexpr std::uint32_t none = 0xffffffffu;

  /// Empty tree over config.world. Throws SpatialBuildError on an empty or non-finite world, a
  /// looseness < 1 or NaN, or max_depth > 20.
  explicit LooseTree(const LooseTreeConfig& config) { reset(config); }
  /// Builds by inserting every primitive (handle i = input i). An empty config.world becomes the
  /// bounds of the primitives. Throws SpatialBuildError on bad bounds (naming the primitive).
  [[nodiscard]] static LooseTree build(std::span<const BoxPrimitive> primitives,
                                       LooseTreeConfig config = {}) {
    if (primitives.size() > max_index_primitives) {
      throw SpatialBuildError("LooseTree: " + std::to_string(primitives.size()) +
                              " primitives exceed the 32-bit index limit");
    }
    Aabb all;
    for (std::size_t i = 0; i < primitives.size(); ++i) {
      if (!is_valid_bounds(primitives[i].bounds)) {
        throw SpatialBuildError("LooseTree: primitive " + std::to_string(i) + " (id " +
                                std::to_string(primitives[i].id) + ") has NaN, infinite or inverted bounds");
      }
      all.expand(primitives[i].bounds);
    }
    if (config.world.empty()) config.world = all.empty() ? Aabb{glm::vec3(-1.0f), glm::vec3(1.0f)} : all;
    LooseTree tree(config);
    tree.objects_reserve(primitives.size());
    for (const BoxPrimitive& p : primitives) {
      ObjectHandle h;
      (void)tree.insert(p.id, p.bounds, h);
    }
    return tree;
  }

  /// Inserts an object; `handle` receives its slot. O(depth) plus an occasional split of one cell.
  [[nodiscard]] UpdateStatus insert(PrimitiveId id, const Aabb& bounds, ObjectHandle& handle) {
    if (!is_valid_bounds(bounds)) return UpdateStatus::invalid_bounds;
    std::uint32_t slot;
    if (!free_.empty()) {
      slot = free_.back();
      free_.pop_back();
    } else {
      if (obj_bounds_.size() >= max_index_primitives) return UpdateStatus::full;
      slot = static_cast<std::uint32_t>(obj_bounds_.size());
      obj_bounds_.emplace_back();
      obj_id_.push_back(0);
      obj_node_.push_back(none);
      obj_next_.push_back(none);
      obj_prev_.push_back(none);
    }
    obj_bounds_[slot] = bounds;
    obj_id_[slot] = id;
    place(slot);
    ++alive_;
    handle = slot;
    return UpdateStatus::ok;
  }

  /// Removes an object. O(depth).
  [[nodiscard]] UpdateStatus remove(ObjectHandle handle) {
    if (!alive(handle)) return UpdateStatus::invalid_handle;
    unlink(handle);
    obj_node_[handle] = dead;
    free_.push_back(handle);
    --alive_;
    return UpdateStatus::ok;
  }

  /// Gives an object new bounds. O(1) when it stays in its cell, else remove + insert, O(depth).
  [[nodiscard]] UpdateStatus move(ObjectHandle handle, const Aabb& bounds) {
    if (!alive(handle)) return UpdateStatus::invalid_handle;
    if (!is_valid_bounds(bounds)) return UpdateStatus::invalid_bounds;
    const std::uint32_t n = obj_node_[handle];
    if (n != overflow_node && contains_box(cell_loose_box(n), bounds) &&
        (nodes_[n].first_child == none || !wants_deeper(n, bounds))) {
      obj_bounds_[handle] = bounds;
      if constexpr (Dim == 2) grow_vertical(n, bounds);
      return UpdateStatus::ok;
    }
    unlink(handle);
    obj_bounds_[handle] = bounds;
    place(handle);
    return UpdateStatus::ok;
  }

  /// True when `handle` is a live object.
  [[nodiscard]] bool alive(ObjectHandle handle) const noexcept {
    return handle < obj_node_.size() && obj_node_[handle] != dead;
  }
  /// Bounds of a live object.
  [[nodiscard]] const Aabb& bounds(ObjectHandle handle) const noexcept { return obj_bounds_[handle]; }
  /// Depth of the cell holding a live object (root = 0; overflow objects report 0).
  [[nodiscard]] std::uint32_t depth_of(ObjectHandle handle) const noexcept {
    const std::uint32_t n = obj_node_[handle];
    return n == overflow_node ? 0u : nodes_[n].depth;
  }
  /// True when the object is in the overflow list (outside the root loose box).
  [[nodiscard]] bool in_overflow(ObjectHandle handle) const noexcept {
    return obj_node_[handle] == overflow_node;
  }
  /// Live objects.
  [[nodiscard]] std::size_t size() const noexcept { return alive_; }
  /// Nodes in the tree now (released child blocks excluded).
  [[nodiscard]] std::size_t live_nodes() const noexcept {
    return nodes_.size() - free_blocks_.size() * arity;
  }
  /// Node slots allocated so far (live plus released ones waiting for reuse).
  [[nodiscard]] std::size_t allocated_nodes() const noexcept { return nodes_.size(); }
  /// The configuration (world made square/cubic).
  [[nodiscard]] const LooseTreeConfig& config() const noexcept { return config_; }
  /// Tight cell of node n (its centre +- its half edge; for Dim = 2 the loose box's y range).
  [[nodiscard]] Aabb cell_box(std::uint32_t n) const noexcept {
    const Node& node = nodes_[n];
    Aabb b{node.center - glm::vec3(node.half), node.center + glm::vec3(node.half)};
    if constexpr (Dim == 2) {
      b.min.y = node.ymin;
      b.max.y = node.ymax;
    }
    return b;
  }
  /// Loose box of node n (for Dim = 2 its y range is the grown range of the subtree's objects).
  [[nodiscard]] Aabb loose_box(std::uint32_t n) const noexcept {
    const Node& node = nodes_[n];
    const float h = node.half * config_.looseness;
    Aabb b{node.center - glm::vec3(h), node.center + glm::vec3(h)};
    if constexpr (Dim == 2) {
      b.min.y = node.ymin;
      b.max.y = node.ymax;
    }
    return b;
  }

  /// See FrustumVisitor (node bounds: the loose box; primitive bounds: the object box).
  template <class V>
  void frustum(V& visitor, QueryScratch&) const {
    static_assert(FrustumVisitor<V, Aabb, Aabb>, "visitor must satisfy FrustumVisitor<V, Aabb, Aabb>");
    for (std::uint32_t o = overflow_first_; o != none; o = obj_next_[o]) {
      const NodeClassification c = visitor.classify_primitive(obj_id_[o], obj_bounds_[o], all_planes);
      if (c.containment != Containment::outside) visitor.emit(obj_id_[o], c.containment);
    }
    struct Item {
      std::uint32_t node;
      PlaneMask mask;
    };
    detail::InlineStack<Item, stack_capacity> stack;
    stack.push({0u, all_planes});
    while (!stack.empty()) {
      const Item it = stack.pop();
      const Node& node = nodes_[it.node];
      if (node.subtree_count == 0) continue;
      const NodeClassification c = visitor.classify_node(it.node, loose_box(it.node), it.mask);
      if (c.containment == Containment::outside) continue;
      if (c.containment == Containment::inside) {
        emit_subtree(it.node, visitor);
        continue;
      }
      for (std::uint32_t o = node.first_object; o != none; o = obj_next_[o]) {
        const NodeClassification pc = visitor.classify_primitive(obj_id_[o], obj_bounds_[o], c.child_mask);
        if (pc.containment != Containment::outside) visitor.emit(obj_id_[o], pc.containment);
      }
      if (node.first_child != none) {
        for (std::uint32_t k = 0; k < arity; ++k) stack.push({node.first_child + k, c.child_mask});
      }
    }
  }

  /// Objects whose box overlaps the closed box q.
  template <class S>
  void overlap(const Aabb& q, S&& sink, QueryScratch&) const {
    static_assert(PrimitiveSink<S>, "sink must be callable with a PrimitiveId");
    walk([&](const Aabb& b) { return detail::boxes_overlap(b, q); }, sink);
  }
  /// Objects whose box overlaps the closed ball q.
  template <class S>
  void overlap(const Sphere& q, S&& sink, QueryScratch&) const {
    static_assert(PrimitiveSink<S>, "sink must be callable with a PrimitiveId");
    if (!(q.radius >= 0.0f)) return;
    walk([&](const Aabb& b) { return detail::sphere_box_overlap(q, b); }, sink);
  }

  /// Closest hit (user intersector); cells are visited in order of ray entry, pruned by best t.
  template <class I>
  [[nodiscard]] RayHit closest_hit(const Ray& ray_in, I&& isect) const {
    static_assert(RayIntersector<I>, "intersector must be callable as float(PrimitiveId, const Ray&)");
    RayHit best;
    if (!detail::ray_is_traceable(ray_in)) return best;
    Ray ray = ray_in;
    const detail::RayBoxTester tester(ray);
    auto test = [&](std::uint32_t o) {
      float t0, t1;
      if (!tester.hit(obj_bounds_[o], ray.tmin, ray.tmax, t0, t1)) return;
      const float t = isect(obj_id_[o], ray);
      if (detail::accepts(ray, t)) {
        ray.tmax = t;
        best = RayHit{obj_id_[o], t};
      }
    };
    for (std::uint32_t o = overflow_first_; o != none; o = obj_next_[o]) test(o);
    struct Item {
      std::uint32_t node;
      float t;
    };
    detail::InlineStack<Item, stack_capacity> stack;
    float t0, t1;
    if (tester.hit(loose_box(0), ray.tmin, ray.tmax, t0, t1)) stack.push({0u, t0});
    while (!stack.empty()) {
      const Item it = stack.pop();
      if (it.t > ray.tmax) continue;
      const Node& node = nodes_[it.node];
      for (std::uint32_t o = node.first_object; o != none; o = obj_next_[o]) test(o);
      if (node.first_child == none) continue;
      std::array<Item, arity> kids;
      std::uint32_t count = 0;
      for (std::uint32_t k = 0; k < arity; ++k) {
        const std::uint32_t c = node.first_child + k;
        if (nodes_[c].subtree_count == 0) continue;
        if (tester.hit(loose_box(c), ray.tmin, ray.tmax, t0, t1)) kids[count++] = {c, t0};
      }
      std::sort(kids.begin(), kids.begin() + count, [](const Item& a, const Item& b) { return a.t > b.t; });
      for (std::uint32_t k = 0; k < count; ++k) stack.push(kids[k]);
    }
    return best;
  }

  /// True when any object is hit in [tmin, tmax].
  template <class I>
  [[nodiscard]] bool any_hit(const Ray& ray, I&& isect) const {
    static_assert(RayIntersector<I>, "intersector must be callable as float(PrimitiveId, const Ray&)");
    if (!detail::ray_is_traceable(ray)) return false;
    const detail::RayBoxTester tester(ray);
    bool found = false;
    walk(
        [&](const Aabb& b) {
          float t0, t1;
          return !found && tester.hit(b, ray.tmin, ray.tmax, t0, t1);
        },
        [&](PrimitiveId id) {
          if (found) return;
          const float t = isect(id, ray);
          found = detail::accepts(ray, t);
        });
    return found;
  }

  /// Cells nearest-first from the eye (children sorted by distance to their tight cells: the
  /// loose boxes of up to all children of a node contain an eye inside it, which would leave
  /// their order to chance); overflow objects come first. enter() gets each node's loose box.
  template <class O>
  void front_to_back(const glm::vec3& eye, O& visitor, QueryScratch&) const {
    static_assert(OrderedVisitor<O, Aabb>, "visitor must satisfy OrderedVisitor<O, Aabb>");
    for (std::uint32_t o = overflow_first_; o != none; o = obj_next_[o]) {
      if (!visitor.visit(obj_id_[o])) return;
    }
    struct Item {
      std::uint32_t node;
      float d;
    };
    detail::InlineStack<Item, stack_capacity> stack;
    stack.push({0u, 0.0f});
    while (!stack.empty()) {
      const Item it = stack.pop();
      const Node& node = nodes_[it.node];
      if (node.subtree_count == 0 || !visitor.enter(it.node, loose_box(it.node))) continue;
      for (std::uint32_t o = node.first_object; o != none; o = obj_next_[o]) {
        if (!visitor.visit(obj_id_[o])) return;
      }
      if (node.first_child == none) continue;
      std::array<Item, arity> kids;
      for (std::uint32_t k = 0; k < arity; ++k) {
        const std::uint32_t c = node.first_child + k;
        kids[k] = {c, detail::box_distance_squared(cell_box(c), eye)};
      }
      std::sort(kids.begin(), kids.end(), [](const Item& a, const Item& b) { return a.d > b.d; });
      for (const Item& k : kids) stack.push(k);
    }
  }

  /// Statistics (SAH cost over loose boxes: sum area/area(root) * (1 + objects in the node)).
  [[nodiscard]] IndexStats stats() const {
    IndexStats s;
    s.primitives = alive_;
    s.references = alive_;
    s.references_per_primitive = alive_ > 0 ? 1.0 : 0.0;
    s.nodes = live_nodes();
    const double root = area_of(loose_box(0));
    for (std::uint32_t n = 0; n < nodes_.size(); ++n) {
      const Node& node = nodes_[n];
      if (node.depth == released_depth) continue;
      if (node.first_child == none) ++s.leaves;
      if (node.subtree_count > 0) s.max_depth = std::max<std::size_t>(s.max_depth, node.depth);
      const double rel = root > 0.0 ? area_of(loose_box(n)) / root : 1.0;
      s.sah_cost += rel * (1.0 + static_cast<double>(node.own_count));
    }
    s.bytes = nodes_.capacity() * sizeof(Node) + obj_bounds_.capacity() * sizeof(Aabb) +
              (obj_id_.capacity() + obj_node_.capacity() + obj_next_.capacity() + obj_prev_.capacity() +
               free_.capacity() + free_blocks_.capacity()) *
                  sizeof(std::uint32_t);
    return s;
  }

  /// Checks every invariant (each object inside its node's loose box, counts, links); for tests.
  [[nodiscard]] bool check_invariants() const {
    std::vector<std::uint32_t> own(nodes_.size(), 0);
    std::size_t live = 0;
    for (std::uint32_t o = 0; o < obj_node_.size(); ++o) {
      const std::uint32_t n = obj_node_[o];
      if (n == dead) continue;
      ++live;
      if (n == overflow_node) continue;
      ++own[n];
      if (!contains_box(loose_box(n), obj_bounds_[o])) return false;
    }
    if (live != alive_) return false;
    std::size_t released = 0;
    for (std::uint32_t n = static_cast<std::uint32_t>(nodes_.size()); n-- > 0;) {
      const Node& node = nodes_[n];
      if (node.depth == released_depth) {
        ++released;
        if (own[n] != 0) return false;
        continue;
      }
      if (own[n] != node.own_count) return false;
      std::uint32_t sub = own[n];
      if (node.first_child != none) {
        for (std::uint32_t k = 0; k < arity; ++k) {
          const Node& child = nodes_[node.first_child + k];
          if (child.parent != n || child.depth != node.depth + 1) return false;  // also: not released
          sub += child.subtree_count;
        }
      }
      if (sub != node.subtree_count) return false;
    }
    return released == free_blocks_.size() * arity;
  }

 private:
  static constexpr std::size_t stack_capacity = arity * (depth_limit + 2);
  // A walk pops a cell and pushes at most its `arity` children: arity - 1 pending per level above
  // the deepest cell plus that cell's children (build() rejects max_depth > depth_limit).
  static_assert(stack_capacity >= (arity - 1) * depth_limit + arity,
                "loose-tree traversal stacks must hold a depth_limit-deep walk");
  static constexpr std::uint32_t dead = 0xfffffffeu;
  static constexpr std::uint32_t overflow_node = 0xfffffffdu;
  static constexpr std::uint32_t released_depth = 0xffffffffu;  // Node::depth of a free-list node

  struct Node {
    glm::vec3 center{0.0f};
    float half{0.0f};  // half edge of the tight cell
    float ymin{std::numeric_limits<float>::infinity()};
    float ymax{-std::numeric_limits<float>::infinity()};
    std::uint32_t parent{none};
    std::uint32_t first_child{none};
    std::uint32_t first_object{none};
    std::uint32_t own_count{0};
    std::uint32_t subtree_count{0};
    std::uint32_t depth{0};
  };

  static double area_of(const Aabb& b) {
    if (b.empty()) return 0.0;
    const glm::dvec3 s = glm::dvec3(b.max) - glm::dvec3(b.min);
    return 2.0 * (s.x * s.y + s.y * s.z + s.z * s.x);
  }
  static bool contains_box(const Aabb& outer, const Aabb& inner) noexcept {
    bool ok = inner.min.x >= outer.min.x && inner.max.x <= outer.max.x && inner.min.z >= outer.min.z &&
              inner.max.z <= outer.max.z;
    if constexpr (Dim == 3) ok = ok && inner.min.y >= outer.min.y && inner.max.y <= outer.max.y;
    return ok;
  }

  void reset(const LooseTreeConfig& config) {
    if (!is_valid_bounds(config.world))
      throw SpatialBuildError("LooseTree: world box is empty, NaN or infinite");
    if (!(config.looseness >= 1.0f) || !std::isfinite(config.looseness)) {
      throw SpatialBuildError("LooseTree: looseness must be a finite number >= 1");
    }
    if (config.max_depth > depth_limit) {
      throw SpatialBuildError("LooseTree: max_depth " + std::to_string(config.max_depth) + " exceeds " +
                              std::to_string(depth_limit));
    }
    config_ = config;
    const glm::vec3 size = config.world.max - config.world.min;
    float edge = std::max(size.x, size.z);
    if constexpr (Dim == 3) edge = std::max(edge, size.y);
    edge = std::max(edge, 1e-6f * (1.0f + glm::length(config.world.center())));
    // Slightly larger than the world so objects on its max faces are inside the root cell.
    edge *= 1.0f + 1e-5f;
    config_.world =
        Aabb{config.world.center() - glm::vec3(edge * 0.5f), config.world.center() + glm::vec3(edge * 0.5f)};
    nodes_.clear();
    Node root;
    root.center = config.world.center();
    root.half = edge * 0.5f;
    nodes_.push_back(root);
  }

  void objects_reserve(std::size_t n) {
    obj_bounds_.reserve(n);
    obj_id_.reserve(n);
    obj_node_.reserve(n);
    obj_next_.reserve(n);
    obj_prev_.reserve(n);
  }

  // Deepest level whose cells can hold the object (loose margin (looseness - 1)/2 cell edges).
  std::uint32_t target_depth(const Aabb& b) const noexcept {
    const glm::vec3 e = b.max - b.min;
    float size = std::max(e.x, e.z);
    if constexpr (Dim == 3) size = std::max(size, e.y);
    const float k = config_.looseness - 1.0f;
    if (k <= 1e-6f) return config_.max_depth;  // classic tree: containment alone decides
    std::uint32_t d = 0;
    float cell = nodes_[0].half * 2.0f;
    while (d < config_.max_depth && size <= k * cell * 0.5f) {
      cell *= 0.5f;
      ++d;
    }
    return d;
  }

  // target_depth(b) > nodes_[n].depth without the loop over levels (move()'s hot path): the
  // loop descends past depth D exactly when D < max_depth and size <= k * (cell edge at D) / 2,
  // and that edge is 2 * half (halved exactly per level), so k * edge / 2 == k * half in float.
  bool wants_deeper(std::uint32_t n, const Aabb& b) const noexcept {
    const Node& node = nodes_[n];
    if (node.depth >= config_.max_depth) return false;
    const float k = config_.looseness - 1.0f;
    if (k <= 1e-6f) return true;  // classic tree: target_depth() is max_depth
    const glm::vec3 e = b.max - b.min;
    float size = std::max(e.x, e.z);
    if constexpr (Dim == 3) size = std::max(size, e.y);
    return size <= k * node.half;
  }

  std::uint32_t child_slot(const Node& node, const glm::vec3& c) const noexcept {
    if constexpr (Dim == 3) {
      return (c.x >= node.center.x ? 1u : 0u) | (c.y >= node.center.y ? 2u : 0u) |
             (c.z >= node.center.z ? 4u : 0u);
    } else {
      return (c.x >= node.center.x ? 1u : 0u) | (c.z >= node.center.z ? 2u : 0u);
    }
  }

  void split(std::uint32_t n) {
    std::uint32_t first;
    if (!free_blocks_.empty()) {
      first = free_blocks_.back();
      free_blocks_.pop_back();
    } else {
      first = static_cast<std::uint32_t>(nodes_.size());
      nodes_.resize(nodes_.size() + arity);
    }
    const Node parent = nodes_[n];
    for (std::uint32_t k = 0; k < arity; ++k) {
      Node c;
      const float q = parent.half * 0.5f;
      c.center = parent.center;
      c.center.x += (k & 1u) ? q : -q;
      if constexpr (Dim == 3) {
        c.center.y += (k & 2u) ? q : -q;
        c.center.z += (k & 4u) ? q : -q;
      } else {
        c.center.z += (k & 2u) ? q : -q;
      }
      c.half = q;
      c.parent = n;
      c.depth = parent.depth + 1;
      nodes_[first + k] = c;
    }
    nodes_[n].first_child = first;
    // Push down the node's objects that fit a child (one level; they may go deeper later).
    std::uint32_t o = nodes_[n].first_object;
    while (o != none) {
      const std::uint32_t next = obj_next_[o];
      if (target_depth(obj_bounds_[o]) > nodes_[n].depth) {
        const std::uint32_t c = first + child_slot(nodes_[n], obj_bounds_[o].center());
        if (contains_box(cell_loose_box(c), obj_bounds_[o])) {
          unlink(o, Release::keep);  // the new children must survive their parent emptying
          link(o, c);
        }
      }
      o = next;
    }
  }

  // Loose box of the cell itself (for Dim = 2 with an unbounded y range).
  Aabb cell_loose_box(std::uint32_t n) const noexcept {
    const Node& node = nodes_[n];
    const float h = node.half * config_.looseness;
    Aabb b{node.center - glm::vec3(h), node.center + glm::vec3(h)};
    if constexpr (Dim == 2) {
      b.min.y = -std::numeric_limits<float>::infinity();
      b.max.y = std::numeric_limits<float>::infinity();
    }
    return b;
  }

  void place(std::uint32_t o) {
    const Aabb& b = obj_bounds_[o];
    if (!contains_box(cell_loose_box(0), b)) {
      link(o, overflow_node);
      return;
    }
    const std::uint32_t target = target_depth(b);
    const glm::vec3 c = b.center();
    std::uint32_t n = 0;
    while (nodes_[n].depth < target) {
      if (nodes_[n].first_child == none) {
        if (config_.leaf_capacity > 0 && nodes_[n].own_count < config_.leaf_capacity) break;
        split(n);
      }
      const std::uint32_t child = nodes_[n].first_child + child_slot(nodes_[n], c);
      if (!contains_box(cell_loose_box(child), b)) break;  // rounding at the loose margin
      n = child;
    }
    link(o, n);
  }

  void link(std::uint32_t o, std::uint32_t n) {
    obj_node_[o] = n;
    obj_prev_[o] = none;
    if (n == overflow_node) {
      obj_next_[o] = overflow_first_;
      if (overflow_first_ != none) obj_prev_[overflow_first_] = o;
      overflow_first_ = o;
      return;
    }
    Node& node = nodes_[n];
    obj_next_[o] = node.first_object;
    if (node.first_object != none) obj_prev_[node.first_object] = o;
    node.first_object = o;
    ++node.own_count;
    for (std::uint32_t p = n; p != none; p = nodes_[p].parent) ++nodes_[p].subtree_count;
    if constexpr (Dim == 2) grow_vertical(n, obj_bounds_[o]);
  }

  enum class Release : bool { keep, empty_children };
  void unlink(std::uint32_t o, Release release = Release::empty_children) {
    const std::uint32_t n = obj_node_[o];
    const std::uint32_t prev = obj_prev_[o];
    const std::uint32_t next = obj_next_[o];
    if (next != none) obj_prev_[next] = prev;
    if (n == overflow_node) {
      if (prev != none) {
        obj_next_[prev] = next;
      } else {
        overflow_first_ = next;
      }
      return;
    }
    if (prev != none) {
      obj_next_[prev] = next;
    } else {
      nodes_[n].first_object = next;
    }
    --nodes_[n].own_count;
    std::uint32_t highest_empty_below = none;  // highest node on the path whose children are empty
    for (std::uint32_t p = n; p != none; p = nodes_[p].parent) {
      Node& node = nodes_[p];
      if (--node.subtree_count == 0 && Dim == 2) {
        node.ymin = std::numeric_limits<float>::infinity();
        node.ymax = -std::numeric_limits<float>::infinity();
      }
      if (node.first_child != none && node.subtree_count == node.own_count) highest_empty_below = p;
    }
    if (highest_empty_below != none && release == Release::empty_children)
      release_children(highest_empty_below);
  }

  // Puts every child block below n on the free list (their subtrees hold no object).
  void release_children(std::uint32_t n) {
    detail::InlineStack<std::uint32_t, stack_capacity> blocks;
    blocks.push(nodes_[n].first_child);
    nodes_[n].first_child = none;
    while (!blocks.empty()) {
      const std::uint32_t first = blocks.pop();
      for (std::uint32_t k = 0; k < arity; ++k) {
        Node& child = nodes_[first + k];
        if (child.first_child != none) blocks.push(child.first_child);
        child = Node{};
        child.depth = released_depth;
      }
      free_blocks_.push_back(first);
    }
  }

  // Quadtree only: the y range of a node grows to cover its subtree's objects (shrinks to empty
  // when the subtree empties), keeping node boxes conservative in 3D.
  void grow_vertical(std::uint32_t n, const Aabb& b) {
    for (std::uint32_t p = n; p != none; p = nodes_[p].parent) {
      Node& node = nodes_[p];
      if (b.min.y >= node.ymin && b.max.y <= node.ymax) break;  // ancestors already cover it
      node.ymin = std::min(node.ymin, b.min.y);
      node.ymax = std::max(node.ymax, b.max.y);
    }
  }

  template <class V>
  void emit_subtree(std::uint32_t root, V& visitor) const {
    detail::InlineStack<std::uint32_t, stack_capacity> stack;
    stack.push(root);
    while (!stack.empty()) {
      const Node& node = nodes_[stack.pop()];
      if (node.subtree_count == 0) continue;
      for (std::uint32_t o = node.first_object; o != none; o = obj_next_[o])
        visitor.emit(obj_id_[o], Containment::inside);
      if (node.first_child != none) {
        for (std::uint32_t k = 0; k < arity; ++k) stack.push(node.first_child + k);
      }
    }
  }

  template <class Test, class S>
  void walk(Test&& test, S&& sink) const {
    for (std::uint32_t o = overflow_first_; o != none; o = obj_next_[o]) {
      if (test(obj_bounds_[o])) sink(obj_id_[o]);
    }
    detail::InlineStack<std::uint32_t, stack_capacity> stack;
    stack.push(0u);
    while (!stack.empty()) {
      const std::uint32_t n = stack.pop();
      const Node& node = nodes_[n];
      if (node.subtree_count == 0 || !test(loose_box(n))) continue;
      for (std::uint32_t o = node.first_object; o != none; o = obj_next_[o]) {
        if (test(obj_bounds_[o])) sink(obj_id_[o]);
      }
      if (node.first_child != none) {
        for (std::uint32_t k = 0; k < arity; ++k) stack.push(node.first_child + k);
      }
    }
  }

  LooseTreeConfig config_;
  std::vector<Node> nodes_;
  std::vector<Aabb> obj_bounds_;
  std::vector<PrimitiveId> obj_id_;
  std::vector<std::uint32_t> obj_node_, obj_next_, obj_prev_;
  std::vector<std::uint32_t> free_;
  std::vector<std::uint32_t> free_blocks_;  // first node of each released child block
  std::uint32_t overflow_first_{none};
  std::size_t alive_{0};
};

}  // namespace cullkit
