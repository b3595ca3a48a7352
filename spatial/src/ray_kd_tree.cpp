// RayKdTree: the KdTree's nodes with leaf-ordered triangle blocks, traced front to back with the
// 4-wide edge test of triangle_block_test.hpp.
#include <cullkit/spatial/build_error.hpp>
#include <cullkit/spatial/ray_kd_tree.hpp>

#include <algorithm>
#include <limits>
#include <string>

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

template <bool Any>
RayHit RayKdTree::trace(const Ray& ray) const noexcept {
  RayHit best;
  if (root_ == RayKdNode::empty || !detail::ray_is_traceable(ray)) return best;
  const detail::WideTriangleTest wt(ray);
  if (!wt.shear.valid) return best;
  const detail::RayBoxTester tester(ray);
  float t0, t1;
  if (!tester.hit(root_box_, ray.tmin, ray.tmax, t0, t1)) return best;
  float tmax = ray.tmax;
  // Scans `triangles` triangles from `block0`; true when an any-hit query may stop.
  auto scan = [&](std::uint32_t block0, std::uint32_t triangles) __attribute__((always_inline)) {
    return detail::scan_blocks(wt, block0, triangles, blocks_, ray.tmin, tmax, [&](float t, PrimitiveId id) {
      if constexpr (Any) {
        best = RayHit{id, t};
        return true;
      } else {
        // An exact tie goes to the smaller id, as in the RayBvh.
        if (t < tmax || id < best.id) {
          tmax = t;
          best = RayHit{id, t};
        }
        return false;
      }
    });
  };
  struct Item {
    RayKdRef ref;
    std::uint32_t count;  // stored triangle count of a leaf
    float t0, t1;
  };
  // One slot more than the deepest path: every inner node writes its far child to stack[sp] and
  // advances sp only when it pushes.
  Item stack[KdTree::stack_capacity + 1];
  std::size_t sp = 0;
  RayKdRef cur = root_;
  std::uint32_t cur_count = root_count_;
  for (;;) {
    while (!(cur & RayKdNode::leaf_flag)) {
      const RayKdNode& node = nodes_[cur];
      // Resident triangles: a hit point of one lies in a cell below this node, so testing them
      // here (before any of those cells) keeps the early exit below exact.
      if (node.has_resident()) [[unlikely]] {
        const auto it = std::lower_bound(resident_.begin(), resident_.end(), cur,
                                         [](const RayKdRun& r, std::uint32_t v) { return r.key < v; });
        if (scan(it->first_block, it->triangles)) return best;
      }
      const std::uint32_t a = node.axis();
      const float o = ray.origin[static_cast<int>(a)];
      const float d = ray.direction[static_cast<int>(a)];
      const int near_side = o < node.split || (o == node.split && d <= 0.0f) ? 0 : 1;
      const int far_side = 1 - near_side;
      // Branch-free choice (selects instead of jumps the predictor cannot learn): ts is where
      // the ray crosses the plane. A ray parallel to the plane (d = 0) has inv = +-inf, so ts is
      // +-inf or NaN and it stays on the near side, as when the plane lies behind the origin
      // (ts <= 0 or NaN) or beyond the cell (ts > t1). Before the cell (ts < t0) only the far
      // side; inside the cell both: near now on [t0, ts], far pushed with [ts, t1].
      const float ts = (node.split - o) * tester.inv[static_cast<int>(a)];
      const bool crosses = ts > 0.0f && ts <= t1;
      const bool far_only = crosses && ts < t0;
      const bool both = crosses && !far_only;
      const RayKdRef far_ref = node.child[far_side];
      const std::uint32_t far_count = node.leaf_count(far_side);
      const bool push = both && far_ref != RayKdNode::empty;
      if (push) {
        // Visited once the near side is done: fetch its node, or the three cache lines of its
        // first block (160 bytes), meanwhile.
        if (far_ref & RayKdNode::leaf_flag) {
          const char* b = reinterpret_cast<const char*>(&blocks_[far_ref & ~RayKdNode::leaf_flag]);
          __builtin_prefetch(b);
          __builtin_prefetch(b + 64);
          __builtin_prefetch(b + 128);
        } else {
          __builtin_prefetch(&nodes_[far_ref]);
        }
      }
      stack[sp] = Item{far_ref, far_count, ts, t1};
      sp += push ? 1u : 0u;
      cur = far_only ? far_ref : node.child[near_side];
      cur_count = far_only ? far_count : node.leaf_count(near_side);
      t1 = both ? ts : t1;
    }
    if (cur != RayKdNode::empty) {
      const std::uint32_t block0 = cur & ~RayKdNode::leaf_flag;
      const std::uint32_t triangles = leaf_triangles(cur, cur_count);
      // Request every cache line of the leaf (up to 2 KiB) at once: the misses then overlap
      // instead of waiting for the hardware prefetcher to notice the stream (+10% rays/s on the
      // 1M-triangle scene, measured; more memory-level parallelism than one stream).
      const char* bytes = reinterpret_cast<const char*>(&blocks_[block0]);
      const std::size_t lines = std::min<std::size_t>((triangles + 3) / 4 * sizeof(TriangleBlock), 2048) / 64;
      for (std::size_t l = 1; l < lines; ++l) __builtin_prefetch(bytes + 64 * l);
      if (scan(block0, triangles)) return best;
    }
    // Early exit: the best hit lies before this cell's exit, so no later cell can beat it
    // (a small margin covers rounding of the split parameters).
    if (best.hit() && best.t <= t1 * (1.0f - 4.0f * std::numeric_limits<float>::epsilon())) return best;
    for (;;) {
      if (sp == 0) return best;
      const Item it = stack[--sp];
      if (it.t0 > tmax) continue;
      cur = it.ref;
      cur_count = it.count;
      t0 = it.t0;
      t1 = it.t1;
      break;
    }
  }
}

RayHit RayKdTree::closest_hit(const Ray& ray) const noexcept {
  return trace<false>(ray);
}

bool RayKdTree::any_hit(const Ray& ray) const noexcept {
  return trace<true>(ray).hit();
}

}  // namespace cullkit
