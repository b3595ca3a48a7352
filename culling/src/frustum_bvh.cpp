// Single-view frustum traversal of the BVH, specialised for speed at a million objects: node
// tests with plane masking and plane coherency (the same classify() as the generic visitor, so
// results are identical), intersecting leaves classified by the SIMD batch kernel over leaf-order
// SoA boxes against only the planes still in the mask, and fully-inside subtrees emitted as one
// contiguous range of leaf slots (ids copied with one insert, kept triangles from a prefix sum)
// instead of one visitor call per object.
#include "culler_impl.hpp"

#include <cullkit/spatial/bvh.hpp>

#include <algorithm>
#include <limits>

namespace cullkit::detail {

namespace {

// Half the surface area in double, 0 for an empty box: the per-node SAH term (double, so that
// no finite box overflows; the refit is bound by memory traffic, not by this arithmetic).
double half_area(const Aabb& b) noexcept {
  if (b.empty()) return 0.0;
  const glm::dvec3 d = glm::dvec3(b.max) - glm::dvec3(b.min);
  return d.x * d.y + d.y * d.z + d.z * d.x;
}

}  // namespace

void FlatBvh::build(const Bvh& bvh, std::span<const std::uint32_t> object_triangles, std::size_t ids_total) {
  const std::span<const BvhNode> ns = bvh.nodes();
  const std::span<const PrimitiveId> lid = bvh.leaf_ids();
  const std::span<const Aabb> lb = bvh.leaf_bounds();
  nodes.assign(ns.begin(), ns.end());
  ids.assign(lid.begin(), lid.end());
  const std::size_t n = ids.size();
  cx.resize(n), cy.resize(n), cz.resize(n), ex.resize(n), ey.resize(n), ez.resize(n);
  triangle_prefix.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const glm::vec3 c = lb[i].center(), e = lb[i].half_extents();
    cx[i] = c.x, cy[i] = c.y, cz[i] = c.z, ex[i] = e.x, ey[i] = e.y, ez[i] = e.z;
    triangle_prefix[i + 1] = triangle_prefix[i] + object_triangles[ids[i]];
  }
  slot_of.assign(ids_total, no_index);
  dead = 0;
  for (std::size_t i = 0; i < n; ++i) slot_of[ids[i]] = static_cast<std::uint32_t>(i);
  slot_box.assign(lb.begin(), lb.end());
  // refit() refits the flagged leaves first, then the inner nodes in descending (bottom-up)
  // order, so neither pass branches on the node kind.
  leaf_nodes.clear();
  inner_nodes.clear();
  leaf_of_slot.assign(n, 0);
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    if (nodes[k].count == 0) continue;
    const auto leaf = static_cast<std::uint32_t>(leaf_nodes.size());
    for (std::uint32_t i = nodes[k].first; i < nodes[k].first + nodes[k].count; ++i) leaf_of_slot[i] = leaf;
    leaf_nodes.push_back(static_cast<std::uint32_t>(k));
  }
  leaf_dirty.assign((leaf_nodes.size() + 63) / 64, 0);
  leaf_share.resize(leaf_nodes.size());
  leaf_area = 0.0;
  for (std::size_t j = 0; j < leaf_nodes.size(); ++j) {
    const BvhNode& nd = nodes[leaf_nodes[j]];
    leaf_share[j] = half_area(nd.box) * nd.count;
    leaf_area += leaf_share[j];
  }
  for (std::size_t k = nodes.size(); k-- > 0;) {
    if (nodes[k].count == 0) inner_nodes.push_back(static_cast<std::uint32_t>(k));
  }
  weighted_area = -1.0;  // summed on the first refit()
  // Subtree slot ranges: preorder, so a node's range ends where its last descendant's ends.
  // Children follow their parent, so a reverse sweep sees both children before the parent.
  range_begin.assign(nodes.size(), 0);
  range_end.assign(nodes.size(), 0);
  for (std::size_t k = nodes.size(); k-- > 0;) {
    const BvhNode& nd = nodes[k];
    if (nd.count > 0) {
      range_begin[k] = nd.first;
      range_end[k] = nd.first + nd.count;
    } else {
      range_begin[k] = std::min(range_begin[k + 1], range_begin[nd.first]);
      range_end[k] = std::max(range_end[k + 1], range_end[nd.first]);
    }
  }
}

void FlatBvh::kill(std::uint32_t id) noexcept {
  // A negative extent marks an empty box: the batch kernel reports it outside every frustum,
  // range emission skips it, and refit() leaves it out of its leaf's box.
  const std::uint32_t i = slot_of[id];
  cx[i] = cy[i] = cz[i] = 0.0f;
  ex[i] = ey[i] = ez[i] = -1.0f;
  slot_box[i] = Aabb{};  // empty: adds nothing to its leaf's union
  const std::uint32_t leaf = leaf_of_slot[i];
  leaf_dirty[leaf >> 6] |= std::uint64_t{1} << (leaf & 63u);
  slot_of[id] = no_index;
  ++dead;
}

double FlatBvh::refit() noexcept {
  if (nodes.empty()) return 0.0;
  // Node boxes are unions of the objects' own min/max boxes (slot_box, leaf order), exactly as
  // Bvh::build makes them, not of the SoA centre/extent copies, so a refit tree bounds what a
  // fresh build bounds. Two passes, neither branching on the node kind. First the leaves whose
  // bit is set (one bit per leaf, found 64 at a time with a count of trailing zeros, so
  // unchanged leaves cost neither a load nor a mispredicted branch, and flagged ones are
  // visited in memory order): the box from its slots' boxes, and the SoA copies of all its
  // slots rewritten from them (the same values for the slots that did not move). Then the inner
  // nodes in descending index order (preorder: both children of node k have larger indices, so
  // this is bottom-up), always, branch-free: with movers spread over the tree most of them lie
  // above a moved slot, and an unpredictable per-node branch costs more than the union. The
  // SAH sum is taken in the same passes: unchanged leaves keep their share of it (leaf_share).
  BvhNode* const ns = nodes.data();
  const Aabb* const sb = slot_box.data();
  double leaf_sum = leaf_area;
  for (std::size_t w = 0; w < leaf_dirty.size(); ++w) {
    std::uint64_t bits = leaf_dirty[w];
    leaf_dirty[w] = 0;
    while (bits != 0) {
      const std::size_t leaf = w * 64 + static_cast<std::size_t>(__builtin_ctzll(bits));
      bits &= bits - 1;
      BvhNode& nd = ns[leaf_nodes[leaf]];
      leaf_sum -= leaf_share[leaf];
      // Emptied slots hold the empty box (+inf, -inf): the union skips them without a test.
      glm::vec3 lo(std::numeric_limits<float>::infinity()), hi(-std::numeric_limits<float>::infinity());
      for (std::uint32_t i = nd.first; i < nd.first + nd.count; ++i) {
        const Aabb& b = sb[i];
        lo = glm::min(lo, b.min);
        hi = glm::max(hi, b.max);
        if (b.empty()) {
          cx[i] = cy[i] = cz[i] = 0.0f;  // the emptied-slot marker kill() wrote
          ex[i] = ey[i] = ez[i] = -1.0f;
          continue;
        }
        const glm::vec3 c = b.center(), e = b.half_extents();
        cx[i] = c.x, cy[i] = c.y, cz[i] = c.z, ex[i] = e.x, ey[i] = e.y, ez[i] = e.z;
      }
      nd.box.min = lo;
      nd.box.max = hi;
      leaf_share[leaf] = half_area(nd.box) * nd.count;
      leaf_sum += leaf_share[leaf];
    }
  }
  leaf_area = leaf_sum;
  double inner_area = 0.0;
  for (const std::uint32_t k : inner_nodes) {
    BvhNode& nd = ns[k];
    const BvhNode& a = ns[k + 1];
    const BvhNode& b = ns[nd.first];
    nd.box.min = glm::min(a.box.min, b.box.min);
    nd.box.max = glm::max(a.box.max, b.box.max);
    inner_area += half_area(nd.box);
  }
  weighted_area = 2.0 * (inner_area + static_cast<double>(FlatBvh::box_cost) * leaf_sum);
  const double root = 2.0 * half_area(nodes[0].box);
  return root > 0.0 ? weighted_area / root : static_cast<double>(nodes.size());
}

namespace {

// The traversal; Stamping = the hierarchical occlusion pass reads this frame's node stamps (a
// template parameter so that the frustum-only path carries no per-node stamp branch).
template <bool Stamping>
FlatBvhResult traverse(const FlatBvh& t, const PlaneSet& planes, CoherencyHint* node_hints, SimdLevel simd,
                       ViewScratch& vs, CullReason* out, Containment* scratch,
                       [[maybe_unused]] std::uint32_t* stamp, [[maybe_unused]] std::uint32_t visited) {
  FlatBvhResult res;
  struct Item {
    std::uint32_t node;
    PlaneMask mask;
  };
  // Depth <= Bvh::depth_limit (the build clamps it) and each pop pushes at most two children, so
  // Bvh::stack_capacity entries suffice (static_assert in bvh.hpp).
  Item stack[Bvh::stack_capacity];
  std::size_t top = 0;
  stack[top++] = {0u, planes.full_mask()};
  const AabbSoaView leaf_soa{t.cx, t.cy, t.cz, t.ex, t.ey, t.ez};
  while (top > 0) {
    const Item it = stack[--top];
    const BvhNode& nd = t.nodes[it.node];
    PlaneMask mask = it.mask;
    ++res.nodes_visited;
    const Containment c =
        mask == 0 ? Containment::inside
                  : classify(planes, nd.box, mask, node_hints != nullptr ? node_hints + it.node : nullptr);
    if (c == Containment::outside) continue;
    if constexpr (Stamping) stamp[it.node] = c == Containment::inside ? visited + 1 : visited;
    if (c == Containment::inside) {
      ++res.nodes_inside;
      const std::uint32_t b = t.range_begin[it.node], e = t.range_end[it.node];
      if (t.dead == 0) {
        vs.survivors.insert(vs.survivors.end(), t.ids.begin() + b, t.ids.begin() + e);
        vs.survivor_inside.insert(vs.survivor_inside.end(), e - b, std::uint8_t{1});
        for (std::uint32_t i = b; i < e; ++i) out[t.ids[i]] = CullReason::visible;
        res.triangles_kept += t.triangle_prefix[e] - t.triangle_prefix[b];
        continue;
      }
      // Emptied slots (negative extent) hold objects that left or were removed: skipped.
      for (std::uint32_t i = b; i < e; ++i) {
        if (!(t.ex[i] >= 0.0f)) continue;
        out[t.ids[i]] = CullReason::visible;
        vs.survivors.push_back(t.ids[i]);
        vs.survivor_inside.push_back(1);
        res.triangles_kept += t.triangle_prefix[i + 1] - t.triangle_prefix[i];
      }
      continue;
    }
    if (nd.count == 0) {
      if (top + 2 > Bvh::stack_capacity) {
        // Cannot happen for a tree within max_depth; stay conservative anyway (the whole subtree
        // is kept, and stamped as such).
        if constexpr (Stamping) stamp[it.node] = visited + 1;
        const std::uint32_t b = t.range_begin[it.node], e = t.range_end[it.node];
        for (std::uint32_t i = b; i < e; ++i) {
          if (!(t.ex[i] >= 0.0f)) continue;
          out[t.ids[i]] = CullReason::visible;
          vs.survivors.push_back(t.ids[i]);
          vs.survivor_inside.push_back(0);
          res.triangles_kept += t.triangle_prefix[i + 1] - t.triangle_prefix[i];
        }
        continue;
      }
      stack[top++] = {nd.first, mask};
      stack[top++] = {it.node + 1u, mask};
      continue;
    }
    // Intersecting leaf: batch-test its boxes against the planes still in the mask only (the
    // node box contains them, so they pass every other plane).
    PlaneSet sub;
    for (int k = 0; k < planes.count; ++k) {
      if ((mask & (PlaneMask{1} << k)) == 0) continue;
      const auto i = static_cast<std::size_t>(k), j = static_cast<std::size_t>(sub.count);
      sub.planes[j] = planes.planes[i];
      sub.slack[j] = planes.slack[i];
      ++sub.count;
    }
    const AabbSoaView leaf{leaf_soa.cx.subspan(nd.first, nd.count), leaf_soa.cy.subspan(nd.first, nd.count),
                           leaf_soa.cz.subspan(nd.first, nd.count), leaf_soa.ex.subspan(nd.first, nd.count),
                           leaf_soa.ey.subspan(nd.first, nd.count), leaf_soa.ez.subspan(nd.first, nd.count)};
    classify_aabbs(sub, leaf, std::span<Containment>(scratch, nd.count), simd);
    for (std::uint32_t l = 0; l < nd.count; ++l) {
      if (scratch[l] == Containment::outside) continue;
      const std::uint32_t id = t.ids[nd.first + l];
      out[id] = CullReason::visible;
      vs.survivors.push_back(id);
      vs.survivor_inside.push_back(scratch[l] == Containment::inside ? 1 : 0);
      res.triangles_kept += t.triangle_prefix[nd.first + l + 1] - t.triangle_prefix[nd.first + l];
    }
  }
  return res;
}

}  // namespace

FlatBvhResult frustum_flat_bvh(const FlatBvh& t, const PlaneSet& planes, CoherencyHint* node_hints,
                               SimdLevel simd, ViewScratch& vs, CullReason* out, Containment* scratch,
                               bool stamp) {
  if (t.nodes.empty()) return {};
  // Stamps for the hierarchical occlusion pass (two values per frame; cleared on wrap-around).
  if (!stamp || vs.node_stamp.size() != t.nodes.size()) {
    return traverse<false>(t, planes, node_hints, simd, vs, out, scratch, nullptr, 0);
  }
  if (vs.bvh_stamp >= 0xfffffffcu) {
    std::fill(vs.node_stamp.begin(), vs.node_stamp.end(), 0u);
    vs.bvh_stamp = 0;
  }
  vs.bvh_stamp += 2;
  vs.bvh_stamp_valid = true;
  return traverse<true>(t, planes, node_hints, simd, vs, out, scratch, vs.node_stamp.data(), vs.bvh_stamp);
}

}  // namespace cullkit::detail
