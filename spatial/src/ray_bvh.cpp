// RayBvh: collapse of a binary BVH into 4-wide SoA nodes and Triangle4 leaf blocks, and the
// closest-hit / any-hit traversal with 4-wide (SSE2, the x86-64 baseline) box and edge tests.
//
// The 4-wide triangle test is shared with RayKdTree (triangle_block_test.hpp, where its
// bit-identity argument is); the box test here is bit-identical to detail::RayBoxTester in the
// same way (same float operations per lane, selects that match the scalar ones).
#include <cullkit/spatial/build_error.hpp>
#include <cullkit/spatial/detail/ray_box.hpp>
#include <cullkit/spatial/ray_bvh.hpp>
#include <cullkit/spatial/triangle_intersector.hpp>

#include "ray_stream.hpp"
#include "triangle_block_test.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

namespace cullkit {

namespace {

using detail::F4;
using detail::load4;
using detail::lowest_bit;
using detail::mask_le;
using detail::select_greater;
using detail::select_less;
using detail::splat;
using detail::store4;

float surface_area(const Aabb& b) {
  const glm::vec3 d = glm::max(b.max - b.min, glm::vec3(0.0f));
  return 2.0f * (d.x * d.y + d.y * d.z + d.z * d.x);
}

// ---- build --------------------------------------------------------------------------------------

struct Collapser {
  std::span<const BvhNode> in;
  std::span<const PrimitiveId> leaf_ids;
  const TriangleMeshView& mesh;
  std::uint32_t leaf_max;
  std::vector<std::uint32_t> first;  // first leaf slot of each binary subtree
  std::vector<std::uint32_t> count;  // triangles of each binary subtree
  std::vector<RayBvhNode, detail::HugePageAllocator<RayBvhNode>>& nodes;
  std::vector<TriangleBlock, detail::HugePageAllocator<TriangleBlock>>& blocks;
  std::size_t leaves{0};
  std::uint32_t depth{0};

  [[nodiscard]] bool leaf_like(std::uint32_t b) const { return in[b].count > 0 || count[b] <= leaf_max; }

  // Gathers the triangles of binary subtree b (leaf slots in order) into whole blocks.
  std::uint32_t make_leaf(std::uint32_t b) {
    if (blocks.size() + (count[b] + 3) / 4 >= RayBvhNode::leaf_flag) {
      throw SpatialBuildError("RayBvh: more than 2^31 triangle blocks");
    }
    ++leaves;
    return detail::append_triangle_blocks(leaf_ids.subspan(first[b], count[b]), mesh, blocks);
  }

  static void set_child_box(RayBvhNode& node, int i, const Aabb& box) {
    for (int a = 0; a < 3; ++a) {
      node.bounds[a][i] = box.min[a];
      node.bounds[3 + a][i] = box.max[a];
    }
  }

  // Emits the wide node for binary nodes `kids` (1 or 2 to start with), opening the inner child
  // of largest surface area until four children are collected or all are leaf-like.
  std::uint32_t emit(std::array<std::uint32_t, 4> kids, int k, std::uint32_t level) {
    while (k < 4) {
      int pick = -1;
      float best = -1.0f;
      for (int i = 0; i < k; ++i) {
        if (leaf_like(kids[i])) continue;
        const float a = surface_area(in[kids[i]].box);
        if (a > best) {
          best = a;
          pick = i;
        }
      }
      if (pick < 0) break;
      const std::uint32_t c = kids[pick];
      for (int i = k; i > pick + 1; --i) kids[i] = kids[i - 1];
      kids[pick] = c + 1;
      kids[pick + 1] = in[c].first;
      ++k;
    }
    depth = std::max(depth, level + 1);
    const auto index = static_cast<std::uint32_t>(nodes.size());
    RayBvhNode node{};
    for (int i = 0; i < 4; ++i) {
      for (int a = 0; a < 3; ++a) {
        node.bounds[a][i] = std::numeric_limits<float>::infinity();
        node.bounds[3 + a][i] = -std::numeric_limits<float>::infinity();
      }
      node.child[i] = RayBvhNode::leaf_flag;
      node.triangles[i] = 0;
    }
    nodes.push_back(node);
    for (int i = 0; i < k; ++i) {
      const std::uint32_t c = kids[i];
      std::uint32_t ref = 0;
      std::uint32_t tris = 0;
      if (leaf_like(c)) {
        ref = RayBvhNode::leaf_flag | make_leaf(c);
        tris = count[c];
      } else {
        ref = emit({c + 1, in[c].first, 0, 0}, 2, level + 1);
      }
      RayBvhNode& out = nodes[index];  // emit() may have reallocated
      set_child_box(out, i, in[c].box);
      out.child[i] = ref;
      out.triangles[i] = tris;
    }
    return index;
  }
};

}  // namespace

RayBvh RayBvh::build(std::span<const BvhNode> nodes, std::span<const PrimitiveId> leaf_ids,
                     const TriangleMeshView& mesh, const RayBvhConfig& config) {
  RayBvh out;
  if (nodes.empty()) return out;
  const std::size_t n = nodes.size();
  Collapser c{nodes, leaf_ids, mesh,       std::clamp(config.max_leaf_triangles, 1u, 64u),
              {},    {},       out.nodes_, out.blocks_};
  c.first.resize(n);
  c.count.resize(n);
  // Preorder: both children of node i have larger indices, so one reverse pass sums subtrees.
  for (std::size_t i = n; i-- > 0;) {
    const BvhNode& b = nodes[i];
    if (b.count > 0) {
      if (static_cast<std::size_t>(b.first) + b.count > leaf_ids.size()) {
        throw SpatialBuildError("RayBvh: leaf " + std::to_string(i) + " is past the leaf ids");
      }
      c.first[i] = b.first;
      c.count[i] = b.count;
    } else {
      if (i + 1 >= n || b.first <= i || b.first >= n) {
        throw SpatialBuildError("RayBvh: inner node " + std::to_string(i) + " has bad child indices");
      }
      c.first[i] = c.first[i + 1];
      c.count[i] = c.count[i + 1] + c.count[b.first];
    }
  }
  out.nodes_.reserve(n / 2 + 1);
  out.blocks_.reserve(leaf_ids.size() / 2 + 1);
  if (c.leaf_like(0)) {
    // A root that is a leaf still gets a wide node (one child), so traversal starts at a node.
    c.emit({0, 0, 0, 0}, 1, 0);
  } else {
    c.emit({1, nodes[0].first, 0, 0}, 2, 0);
  }
  out.leaves_ = c.leaves;
  out.depth_ = c.depth;
  if (3 * static_cast<std::size_t>(out.depth_) + 1 > stack_capacity) {
    throw SpatialBuildError("RayBvh: tree depth " + std::to_string(out.depth_) +
                            " exceeds the traversal stack");
  }
  return out;
}

namespace {

// Per-ray constants of both 4-wide tests.
struct WideRay {
  detail::WideTriangleTest triangles;
  float tmin;
  // Slab test: origin and inverse direction per axis, and which bounds row is near / far.
  F4 origin[3];
  F4 inv[3];
  int near_row[3];
  int far_row[3];

  explicit WideRay(const Ray& ray) : triangles(ray), tmin(ray.tmin) {
    const detail::RayBoxTester tester(ray);  // the scalar reference's inverse and signs
    for (int a = 0; a < 3; ++a) {
      origin[a] = splat(ray.origin[a]);
      inv[a] = splat(tester.inv[a]);
      near_row[a] = tester.sign[a] ? 3 + a : a;
      far_row[a] = tester.sign[a] ? a : 3 + a;
    }
  }

  // Slab test of the four children clamped to [tmin, tmax]: lanes hit as a bit mask, entry
  // distances into t_enter. Conservative, and lane for lane the scalar RayBoxTester::hit(): the
  // exit distance of each slab is widened by 8 float epsilons (relative) before the
  // multiplication by the inverse direction, which covers the rounding of the two subtractions
  // and products (at most a few ulp, Ize 2013), so a box the exact ray enters within
  // [tmin, tmax] is never dropped. Entry distances are not widened: they order the children and
  // a subtree whose entry exceeds the best t so far is skipped (as in the binary traversal), which
  // can only lose a triangle hit within the entry's rounding (an ulp) of the best t. A zero direction
  // component gives inv = +-inf; an origin on that slab plane gives 0 * inf = NaN, which the selects ignore
  // (the closed slab contains the ray); empty child boxes (min +inf, max -inf) give entry +inf > exit -inf
  // and never hit.
  CULLKIT_ALWAYS_INLINE unsigned boxes(const RayBvhNode& node, float tmax, float* t_enter) const {
    const F4 widen = splat(1.0f + 8.0f * std::numeric_limits<float>::epsilon());
    F4 lo = splat(tmin);
    F4 hi = splat(tmax);
    for (int a = 0; a < 3; ++a) {
      const F4 tn = (load4(node.bounds[near_row[a]]) - origin[a]) * inv[a];
      const F4 tf = ((load4(node.bounds[far_row[a]]) - origin[a]) * widen) * inv[a];
      lo = select_greater(tn, lo);
      hi = select_less(tf, hi);
    }
    store4(t_enter, lo);
    return mask_le(lo, hi);
  }
};

struct StackItem {
  std::uint32_t ref;
  std::uint32_t triangles;
  float t;
};

// Every triangle of the leaf `leaf` the ray hits in [tmin, tmax]: on_hit(t, id) (see
// detail::scan_blocks).
template <class OnHit>
CULLKIT_ALWAYS_INLINE bool scan_leaf(const WideRay& wr, const StackItem& leaf,
                                     std::span<const TriangleBlock> blocks, float tmin, const float& tmax,
                                     OnHit&& on_hit) {
  return detail::scan_blocks(wr.triangles, leaf.ref & ~RayBvhNode::leaf_flag, leaf.triangles, blocks, tmin,
                             tmax, on_hit);
}

}  // namespace

// One ray's traversal as a resumable state machine: advance() visits one node or leaf and
// returns false once the ray is finished (result() is then its answer). Single rays call it in
// a loop (run()); interleaved rays (ray_stream.hpp) call step(), which also requests the memory
// the next visit reads. The visits and their order are the same either way, and so are the
// results. Closest hit visits children nearest first and skips subtrees entered beyond the best
// hit; any hit takes them in slot order and stops at the first hit.
template <bool Any>
class RayBvh::Trace {
 public:
  CULLKIT_ALWAYS_INLINE Trace(const RayBvh& bvh, const Ray& ray) noexcept
      : bvh_(bvh),
        wr_(ray),
        tmax_(ray.tmax),
        running_(!bvh.nodes_.empty() && detail::ray_is_traceable(ray) && wr_.triangles.shear.valid),
        cur_{0u, 0u, ray.tmin} {}

  // False when the ray was finished before any visit (untraceable, or an empty tree).
  [[nodiscard]] bool running() const noexcept { return running_; }
  // The answer once advance() has returned false (any hit: the first hit found).
  [[nodiscard]] RayHit result() const noexcept { return best_; }

  // Visits the current node or leaf and moves to the next; false when the ray is finished.
  CULLKIT_ALWAYS_INLINE bool advance() noexcept {
    if (cur_.ref & RayBvhNode::leaf_flag) {
      if (scan_leaf(wr_, cur_, bvh_.blocks_, wr_.tmin, tmax_, [&](float t, PrimitiveId id) {
            if constexpr (Any) {
              best_ = RayHit{id, t};
              return true;
            } else {
              // An exact tie (shared edge or vertex, duplicate triangle) goes to the smaller id,
              // so the answer does not depend on the visiting order or the leaf size.
              if (t < tmax_ || id < best_.id) {
                tmax_ = t;
                best_ = RayHit{id, t};
              }
              return false;
            }
          })) {
        return false;
      }
    } else {
      const RayBvhNode& node = bvh_.nodes_[cur_.ref];
      alignas(16) float t_enter[4];
      unsigned hits = wr_.boxes(node, tmax_, t_enter);
      if (hits != 0) {
        if constexpr (Any) {
          const int first = lowest_bit(hits);
          for (unsigned m = hits & (hits - 1); m != 0; m &= m - 1) {
            const int i = lowest_bit(m);
            stack_[sp_++] = {node.child[i], node.triangles[i], t_enter[i]};
          }
          cur_ = {node.child[first], node.triangles[first], t_enter[first]};
          return true;
        } else {
          if ((hits & (hits - 1)) == 0) {  // one child: descend without touching the stack
            const int i = lowest_bit(hits);
            cur_ = {node.child[i], node.triangles[i], t_enter[i]};
            return true;
          }
          // Several: order by entry distance (insertion sort, stable), push the far ones.
          StackItem order[4];
          int k = 0;
          for (; hits != 0; hits &= hits - 1) {
            const int i = lowest_bit(hits);
            const StackItem item{node.child[i], node.triangles[i], t_enter[i]};
            int p = k++;
            while (p > 0 && order[p - 1].t > item.t) {
              order[p] = order[p - 1];
              --p;
            }
            order[p] = item;
          }
          for (int i = k - 1; i > 0; --i) stack_[sp_++] = order[i];
          cur_ = order[0];
          return true;
        }
      }
    }
    // Next subtree whose entry is not beyond the best hit so far.
    do {
      if (sp_ == 0) return false;
      cur_ = stack_[--sp_];
    } while (!Any && cur_.t > tmax_);
    return true;
  }

  // Every visit to the end (single rays).
  CULLKIT_ALWAYS_INLINE void run() noexcept {
    while (advance()) {
    }
  }

  // advance(), then a prefetch of what the next visit reads (both lines of a node, or the
  // leaf's blocks up to 2 KiB).
  CULLKIT_ALWAYS_INLINE bool step() noexcept {
    if (!advance()) return false;
    const char* bytes;
    std::size_t size;
    if (cur_.ref & RayBvhNode::leaf_flag) {
      bytes = reinterpret_cast<const char*>(&bvh_.blocks_[cur_.ref & ~RayBvhNode::leaf_flag]);
      size = std::min<std::size_t>((cur_.triangles + 3) / 4 * sizeof(TriangleBlock), 2048);
    } else {
      bytes = reinterpret_cast<const char*>(&bvh_.nodes_[cur_.ref]);
      size = sizeof(RayBvhNode);
    }
    for (std::size_t off = 0; off < size; off += 64) __builtin_prefetch(bytes + off);
    return true;
  }

 private:
  const RayBvh& bvh_;
  WideRay wr_;
  float tmax_;
  bool running_;
  RayHit best_;
  StackItem cur_;
  std::size_t sp_{0};
  StackItem stack_[stack_capacity];
};

RayHit RayBvh::closest_hit(const Ray& ray) const noexcept {
  return detail::trace_one<Trace<false>>(*this, ray);
}

bool RayBvh::any_hit(const Ray& ray) const noexcept {
  return detail::trace_one<Trace<true>>(*this, ray).hit();
}

bool RayBvh::closest_hits(std::span<const Ray> rays, std::span<RayHit> hits,
                          RayBatchMode mode) const noexcept {
  return detail::batch_closest_hits<Trace<false>>(*this, rays, hits, mode);
}

bool RayBvh::any_hits(std::span<const Ray> rays, std::span<std::uint8_t> occluded,
                      RayBatchMode mode) const noexcept {
  return detail::batch_any_hits<Trace<true>>(*this, rays, occluded, mode);
}

}  // namespace cullkit
