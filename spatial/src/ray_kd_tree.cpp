// RayKdTree: the KdTree's nodes with leaf-ordered triangle blocks, traced front to back with the
// 4-wide edge test of triangle_block_test.hpp.
#include <cullkit/spatial/build_error.hpp>
#include <cullkit/spatial/ray_kd_tree.hpp>

#include <algorithm>
#include <limits>
#include <string>

#include "ray_stream.hpp"
#include "triangle_block_test.hpp"

namespace cullkit {

RayKdTree RayKdTree::build(const KdTree& tree, const TriangleMeshView& mesh) {
  RayKdTree out;
  const std::span<const KdNode> in = tree.nodes();
  if (in.empty()) return out;
  const std::span<const std::uint32_t> refs = tree.references();
  const std::span<const std::uint32_t> resident = tree.resident();
  const std::span<const std::uint32_t> resident_first = tree.resident_first();
  const std::span<const PrimitiveId> ids = tree.ids();
  out.root_box_ = tree.bounds();
  // Exact block count first: one allocation, so the huge-page advice covers all of it and no
  // regrowth copies 100 MB.
  std::size_t block_total = 0;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const std::size_t own =
        in[i].leaf() ? in[i].payload() : std::size_t{resident_first[i + 1] - resident_first[i]};
    block_total += (own + 3) / 4;
  }
  if (block_total >= RayKdNode::leaf_flag - 1u)
    throw SpatialBuildError("RayKdTree: more than 2^31 triangle blocks");
  out.blocks_.reserve(block_total);
  std::vector<PrimitiveId> gathered;
  // Appends the triangles of input indices `inputs` as blocks (within the reservation: the count
  // above is exact); returns the first block.
  auto append = [&](std::span<const std::uint32_t> inputs) {
    gathered.clear();
    for (const std::uint32_t p : inputs) gathered.push_back(p < ids.size() ? ids[p] : RayHit::none);
    return detail::append_triangle_blocks(gathered, mesh, out.blocks_);
  };
  // Pass 1 (preorder): validation, and the leaves' blocks in tree order (leaves near in the tree
  // are near in memory).
  std::vector<RayKdRef> ref_of(in.size(), RayKdNode::empty);
  std::vector<std::uint32_t> count_of(in.size(), 0);
  for (std::size_t i = 0; i < in.size(); ++i) {
    const KdNode& k = in[i];
    if (!k.leaf()) {
      if (k.payload() <= i || k.payload() >= in.size()) {
        throw SpatialBuildError("RayKdTree: inner node " + std::to_string(i) + " has a bad right child");
      }
      continue;
    }
    if (static_cast<std::size_t>(k.first_ref) + k.payload() > refs.size()) {
      throw SpatialBuildError("RayKdTree: leaf " + std::to_string(i) + " is past the references");
    }
    if (k.payload() == 0) continue;
    const std::uint32_t first = append(refs.subspan(k.first_ref, k.payload()));
    ref_of[i] = RayKdNode::leaf_flag | first;
    count_of[i] = k.payload();
    if (k.payload() >= RayKdNode::count_overflow) out.large_leaves_.push_back({first, first, k.payload()});
  }
  // Inner nodes keep the KdTree's preorder (a left child is the next node, often in the same
  // cache line; packing subtrees per line measured no faster).
  std::uint32_t inner = 0;
  for (std::size_t i = 0; i < in.size(); ++i) {
    if (in[i].leaf()) continue;
    if (inner >= RayKdNode::leaf_flag) throw SpatialBuildError("RayKdTree: more than 2^31 inner nodes");
    ref_of[i] = inner++;
  }
  // Pass 2: inner nodes with their children's references, counts and resident triangles.
  out.nodes_.resize(inner);
  for (std::size_t i = 0; i < in.size(); ++i) {
    const KdNode& k = in[i];
    if (k.leaf()) continue;
    RayKdNode& n = out.nodes_[ref_of[i]];
    n.split = k.split;
    n.bits = k.axis();
    const std::size_t kids[2] = {i + 1, k.payload()};
    for (int c = 0; c < 2; ++c) {
      n.child[c] = ref_of[kids[c]];
      n.bits |= std::min(count_of[kids[c]], RayKdNode::count_overflow) << (3 + 14 * c);
    }
    const std::uint32_t r0 = resident_first[i];
    const std::uint32_t r1 = resident_first[i + 1];
    if (r1 > r0) {
      const std::uint32_t first = append(resident.subspan(r0, r1 - r0));
      out.resident_.push_back({ref_of[i], first, r1 - r0});
      n.bits |= 4u;
    }
  }
  out.root_ = ref_of[0];
  out.root_count_ = count_of[0];
  return out;
}

std::uint32_t RayKdTree::leaf_triangles(RayKdRef ref, std::uint32_t stored) const noexcept {
  if (stored < RayKdNode::count_overflow) [[likely]]
    return stored;
  const std::uint32_t first = ref & ~RayKdNode::leaf_flag;
  const auto it = std::lower_bound(large_leaves_.begin(), large_leaves_.end(), first,
                                   [](const RayKdRun& r, std::uint32_t v) { return r.key < v; });
  return it != large_leaves_.end() && it->key == first ? it->triangles : 0u;
}

// One ray's front-to-back traversal as a resumable state machine. The constructor sets it up;
// run() (single rays) or step() (interleaved rays, ray_stream.hpp; false once finished) advance
// it; result() is then its answer. Each ray makes the very same node and leaf visits in the same
// order either way, so both give identical results.
template <bool Any>
class RayKdTree::Trace {
 public:
  CULLKIT_ALWAYS_INLINE Trace(const RayKdTree& tree, const Ray& ray) noexcept
      : tree_(tree), ray_(ray), wt_(ray), tester_(ray), tmax_(ray.tmax) {
    running_ = tree.root_ != RayKdNode::empty && detail::ray_is_traceable(ray) && wt_.shear.valid &&
               tester_.hit(tree.root_box_, ray.tmin, ray.tmax, t0_, t1_);
    if (!running_) return;
    cur_ = tree.root_;
    cur_count_ = tree.root_count_;
    request_current();
  }

  // False when the ray was finished before any step (untraceable, or it misses the tree).
  [[nodiscard]] bool running() const noexcept { return running_; }
  // The answer once step() has returned false (or running() is false).
  [[nodiscard]] RayHit result() const noexcept { return best_; }

  // One unit of work for an interleaved ray: inner nodes while the next one is in the same cache
  // line (already loaded), or one leaf and the pop after it; false when the ray is finished.
  CULLKIT_ALWAYS_INLINE bool step() noexcept {
    if (cur_ & RayKdNode::leaf_flag) return visit_leaf();
    for (;;) {
      const RayKdRef line = cur_ / nodes_per_line;
      if (!visit_inner()) return false;
      if ((cur_ & RayKdNode::leaf_flag) || cur_ / nodes_per_line != line) return true;
    }
  }

  // Every visit to the end (single rays): the inner nodes down to a leaf, the leaf, again.
  CULLKIT_ALWAYS_INLINE void run() noexcept {
    for (;;) {
      while (!(cur_ & RayKdNode::leaf_flag)) {
        if (!visit_inner()) return;
      }
      if (!visit_leaf()) return;
    }
  }

  // One leaf and the pop after it (the current reference is a leaf); false when finished.
  CULLKIT_ALWAYS_INLINE bool visit_leaf() noexcept {
    if (cur_ != RayKdNode::empty) {
      if (scan(cur_ & ~RayKdNode::leaf_flag, tree_.leaf_triangles(cur_, cur_count_))) return false;
    }
    // Early exit: the best hit lies before this cell's exit, so no later cell can beat it (a
    // small margin covers rounding of the split parameters).
    if (best_.hit() && best_.t <= t1_ * (1.0f - 4.0f * std::numeric_limits<float>::epsilon())) return false;
    for (;;) {
      if (sp_ == 0) return false;
      const Item it = stack_[--sp_];
      if (it.t0 > tmax_) continue;
      cur_ = it.ref;
      cur_count_ = it.count;
      t0_ = it.t0;
      t1_ = it.t1;
      break;
    }
    request_current();
    return true;
  }

 private:
  // The node array is 64-byte aligned (HugePageAllocator), so node i is in line i / 4.
  static constexpr RayKdRef nodes_per_line = 64 / sizeof(RayKdNode);

  struct Item {
    RayKdRef ref;
    std::uint32_t count;  // stored triangle count of a leaf
    float t0, t1;
  };

  // Scans `triangles` triangles from `block0`; true when an any-hit query may stop.
  CULLKIT_ALWAYS_INLINE bool scan(std::uint32_t block0, std::uint32_t triangles) noexcept {
    return detail::scan_blocks(wt_, block0, triangles, tree_.blocks_, ray_.tmin, tmax_,
                               [&](float t, PrimitiveId id) {
                                 if constexpr (Any) {
                                   best_ = RayHit{id, t};
                                   return true;
                                 } else {
                                   // An exact tie goes to the smaller id, as in the RayBvh.
                                   if (t < tmax_ || id < best_.id) {
                                     tmax_ = t;
                                     best_ = RayHit{id, t};
                                   }
                                   return false;
                                 }
                               });
  }

  // Requests the memory the next step reads: the current node, or every cache line of the
  // current leaf (up to 2 KiB) at once. For a leaf the misses then overlap instead of waiting
  // for the hardware prefetcher to notice the stream (+10% rays/s on the 1M-triangle scene for
  // single rays, measured); interleaved rays also hide the node's latency behind other rays.
  CULLKIT_ALWAYS_INLINE void request_current() const noexcept {
    if (!(cur_ & RayKdNode::leaf_flag)) {
      __builtin_prefetch(&tree_.nodes_[cur_]);
      return;
    }
    if (cur_ == RayKdNode::empty) return;
    const std::uint32_t block0 = cur_ & ~RayKdNode::leaf_flag;
    const char* bytes = reinterpret_cast<const char*>(&tree_.blocks_[block0]);
    const std::size_t lines =
        std::min<std::size_t>(
            (std::min(cur_count_, RayKdNode::count_overflow) + 3) / 4 * sizeof(TriangleBlock), 2048) /
        64;
    for (std::size_t l = 0; l < lines; ++l) __builtin_prefetch(bytes + 64 * l);
  }

  CULLKIT_ALWAYS_INLINE bool visit_inner() noexcept {
    const RayKdNode& node = tree_.nodes_[cur_];
    // Resident triangles: a hit point of one lies in a cell below this node, so testing them
    // here (before any of those cells) keeps the early exit exact.
    if (node.has_resident()) [[unlikely]] {
      const auto it = std::lower_bound(tree_.resident_.begin(), tree_.resident_.end(), cur_,
                                       [](const RayKdRun& r, std::uint32_t v) { return r.key < v; });
      if (scan(it->first_block, it->triangles)) return false;
    }
    const std::uint32_t a = node.axis();
    const float o = ray_.origin[static_cast<int>(a)];
    const float d = ray_.direction[static_cast<int>(a)];
    const int near_side = o < node.split || (o == node.split && d <= 0.0f) ? 0 : 1;
    const int far_side = 1 - near_side;
    // Branch-free choice (selects instead of jumps the predictor cannot learn): ts is where the
    // ray crosses the plane. A ray parallel to the plane (d = 0) has inv = +-inf, so ts is +-inf
    // or NaN and it stays on the near side, as when the plane lies behind the origin (ts <= 0 or
    // NaN) or beyond the cell (ts > t1). Before the cell (ts < t0) only the far side; inside the
    // cell both: near now on [t0, ts], far pushed with [ts, t1].
    const float ts = (node.split - o) * tester_.inv[static_cast<int>(a)];
    const bool crosses = ts > 0.0f && ts <= t1_;
    const bool far_only = crosses && ts < t0_;
    const bool both = crosses && !far_only;
    const RayKdRef far_ref = node.child[far_side];
    const std::uint32_t far_count = node.leaf_count(far_side);
    const bool push = both && far_ref != RayKdNode::empty;
    if (push) {
      // Visited once the near side is done: fetch its node, or the three cache lines of its
      // first block (160 bytes), meanwhile.
      if (far_ref & RayKdNode::leaf_flag) {
        const char* b = reinterpret_cast<const char*>(&tree_.blocks_[far_ref & ~RayKdNode::leaf_flag]);
        __builtin_prefetch(b);
        __builtin_prefetch(b + 64);
        __builtin_prefetch(b + 128);
      } else {
        __builtin_prefetch(&tree_.nodes_[far_ref]);
      }
    }
    // One slot more than the deepest path: every inner node writes its far child to stack[sp]
    // and advances sp only when it pushes.
    stack_[sp_] = Item{far_ref, far_count, ts, t1_};
    sp_ += push ? 1u : 0u;
    cur_ = far_only ? far_ref : node.child[near_side];
    cur_count_ = far_only ? far_count : node.leaf_count(near_side);
    t1_ = both ? ts : t1_;
    request_current();
    return true;
  }

  const RayKdTree& tree_;
  Ray ray_;
  detail::WideTriangleTest wt_;
  detail::RayBoxTester tester_;
  RayHit best_;
  float tmax_;
  float t0_{0.0f}, t1_{0.0f};
  RayKdRef cur_{RayKdNode::empty};
  std::uint32_t cur_count_{0};
  bool running_{false};
  std::size_t sp_{0};
  Item stack_[KdTree::stack_capacity + 1];
};

RayHit RayKdTree::closest_hit(const Ray& ray) const noexcept {
  return detail::trace_one<Trace<false>>(*this, ray);
}

bool RayKdTree::any_hit(const Ray& ray) const noexcept {
  return detail::trace_one<Trace<true>>(*this, ray).hit();
}

bool RayKdTree::closest_hits(std::span<const Ray> rays, std::span<RayHit> hits,
                             RayBatchMode mode) const noexcept {
  return detail::batch_closest_hits<Trace<false>>(*this, rays, hits, mode);
}

bool RayKdTree::any_hits(std::span<const Ray> rays, std::span<std::uint8_t> occluded,
                         RayBatchMode mode) const noexcept {
  return detail::batch_any_hits<Trace<true>>(*this, rays, occluded, mode);
}

}  // namespace cullkit
