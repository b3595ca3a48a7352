// The frustum stage: one traversal of the configured structure (flat SoA array, scene graph
// preorder scan, BVH single-view fast path, or a spatial index through its frustum visitor) for
// every view at once, then per view the cluster tests and the frustum counters.
#include "frustum_visitor.hpp"
#include "spatial_structures.hpp"

#include <optional>
#include <span>
#include <type_traits>

namespace cullkit::detail {
namespace {

// What the traversal shared by all views found.
struct SharedTraversal {
  std::uint64_t nodes_visited{0};                    // nodes classified, over all views
  std::uint64_t nodes_inside{0};                     // of which inside every live view
  std::optional<std::uint64_t> fast_triangles_kept;  // set by the BVH single-view fast path
  double ms_per_view{0.0};                           // traversal time, split evenly over the views
};

// Scene-graph hierarchy: preorder scan with skip links (no stack), the child plane mask of each
// depth kept in level_mask.
void frustum_graph(const CullerImpl& c, MultiViewVisitor& vis, std::uint32_t* level_mask) {
  const GraphHierarchy& h = c.graph;
  const std::uint32_t n = static_cast<std::uint32_t>(h.skip.size());
  const GraphVolume vol = c.config.graph_volume;
  std::uint32_t pos = 0;
  while (pos < n) {
    const std::uint32_t d = h.depth[pos];
    const PlaneMask m = d == 0 ? all_planes : level_mask[d - 1];
    NodeClassification nc;
    if (vol == GraphVolume::sphere) {
      nc = vis.classify_node(pos, h.sub_sphere[pos], m);
    } else if (vol == GraphVolume::obb) {
      nc = vis.classify_node(pos, h.sub_obb[pos], m);
    } else {
      nc = vis.classify_node(pos, h.sub_aabb[pos], m);
    }
    if (nc.containment == Containment::outside) {
      pos = h.skip[pos];
      continue;
    }
    if (nc.containment == Containment::inside) {
      const std::uint32_t end = h.object_begin[h.skip[pos]];  // read once: emit stores bytes
      for (std::uint32_t i = h.object_begin[pos]; i < end; ++i) {
        vis.emit(h.preorder_objects[i], Containment::inside);
      }
      pos = h.skip[pos];
      continue;
    }
    const std::uint32_t obj = h.object[pos];
    if (obj != no_index) {
      NodeClassification pc;
      if (vol == GraphVolume::sphere) {
        pc = vis.classify_primitive(obj, h.own_sphere[pos], nc.child_mask);
      } else if (vol == GraphVolume::obb) {
        pc = vis.classify_primitive(obj, h.own_obb[pos], nc.child_mask);
      } else {
        pc = vis.classify_primitive(obj, h.own_aabb[pos], nc.child_mask);
      }
      if (pc.containment != Containment::outside) vis.emit(obj, pc.containment);
    }
    level_mask[d] = nc.child_mask;
    ++pos;
  }
}

// Flat SoA array: every object box through the batch kernel, view by view.
void frustum_flat(const CullerImpl& c, ContextImpl& ctx, MultiViewVisitor& vis) {
  const CullUnits& u = c.units;
  const std::size_t n = u.node.size();
  for (int v = 0; v < vis.views; ++v) {
    classify_aabbs(*vis.planes[v], u.object_soa(), std::span<Containment>(ctx.containment.data(), n),
                   c.config.simd);
    ViewScratch& vs = *vis.scratch[v];
    CullReason* out = vis.out[v];
    for (std::size_t i = 0; i < n; ++i) {
      const Containment k = ctx.containment[i];
      if (k == Containment::outside) continue;
      out[i] = CullReason::visible;
      vs.survivors.push_back(static_cast<std::uint32_t>(i));
      vs.survivor_inside.push_back(k == Containment::inside ? 1 : 0);
    }
  }
}

// A spatial index through its frustum visitor; KD-tree/BSP overflow objects are tested directly.
void frustum_spatial(const CullerImpl& c, ContextImpl& ctx, MultiViewVisitor& vis) {
  for (const std::uint32_t o : c.spatial->overflow) {
    const NodeClassification k = vis.classify_primitive(o, c.units.aabb[o], all_planes);
    if (k.containment != Containment::outside) vis.emit(o, k.containment);
  }
  visit_spatial_index(*c.spatial, [&](const auto& index) { index.frustum(vis, ctx.query_scratch); });
}

// One BVH fast-path layout (the static or the moving tree) through the multi-view visitor
// (cull_views() with several views): node boxes as built or refit, primitives tested with their
// current world boxes, emptied slots (negative extent: removed or moved out) skipped.
void frustum_bvh_views(const CullerImpl& c, const FlatBvh& t, MultiViewVisitor& vis) {
  if (t.nodes.empty()) return;
  struct Item {
    std::uint32_t node;
    PlaneMask mask;
  };
  Item stack[Bvh::stack_capacity];  // depth <= Bvh::depth_limit: see frustum_bvh.cpp
  std::size_t top = 0;
  stack[top++] = {0u, all_planes};
  while (top > 0) {
    const Item it = stack[--top];
    const BvhNode& nd = t.nodes[it.node];
    const NodeClassification nc = vis.classify_node(it.node, nd.box, it.mask);
    if (nc.containment == Containment::outside) continue;
    if (nc.containment == Containment::inside) {
      const std::uint32_t e = t.range_end[it.node];
      for (std::uint32_t i = t.range_begin[it.node]; i < e; ++i) {
        if (t.ex[i] >= 0.0f) vis.emit(t.ids[i], Containment::inside);
      }
      continue;
    }
    if (nd.count > 0 || top + 2 > Bvh::stack_capacity) {
      const std::uint32_t b = nd.count > 0 ? nd.first : t.range_begin[it.node];
      const std::uint32_t e = nd.count > 0 ? nd.first + nd.count : t.range_end[it.node];
      for (std::uint32_t i = b; i < e; ++i) {
        if (!(t.ex[i] >= 0.0f)) continue;
        const std::uint32_t id = t.ids[i];
        const NodeClassification pc = vis.classify_primitive(id, c.units.aabb[id], nc.child_mask);
        if (pc.containment != Containment::outside) vis.emit(id, pc.containment);
      }
      continue;
    }
    stack[top++] = {nd.first, nc.child_mask};
    stack[top++] = {it.node + 1u, nc.child_mask};
  }
}

// Objects whose entry in the built structure is stale (moved or removed after a KD-tree, BSP or
// graph build, removed from a BVH) are taken out of every view's survivors again, then the side
// list (objects moved or added since that build) is tested with the objects' current boxes.
// Returns true when anything was done (the fast path's triangle count no longer applies).
bool follow_motion(const CullerImpl& c, std::span<StageFrame> frames, MultiViewVisitor& vis) {
  const DynamicState& d = c.dyn;
  if (d.detached_count == 0 && d.side.empty()) return false;
  if (d.detached_count > 0) {
    for (StageFrame& f : frames) {
      (void)compact_survivors(*f.scratch, [&](std::uint32_t o, bool) {
        if (d.detached[o] == 0) return true;
        f.objects[o] = CullReason::frustum;
        return false;
      });
    }
  }
  for (const std::uint32_t o : d.side) {
    const NodeClassification k = vis.classify_primitive(o, c.units.aabb[o], all_planes);
    if (k.containment != Containment::outside) vis.emit(o, k.containment);
  }
  // The hierarchical occlusion pass walks the BVH's stamped static-tree nodes and tests the
  // survivors outside that tree (moving tree, side list) one by one; the other structures' side
  // lists have no stamps (only the BVH fast path sets them).
  return true;
}

// Single view of a loose octree / quadtree, KD-tree or BSP: the traversal records each node's
// classification (ViewScratch::tree_stamp) for the hierarchical occlusion pass. The array follows
// the tree's node count, so it grows (allocates) only when the tree does.
void stamp_tree(const CullerImpl& c, MultiViewVisitor& vis, ViewScratch& vs) {
  std::size_t nodes = 0;
  visit_spatial_index(*c.spatial, [&](const auto& index) { nodes = ordered_tree_nodes(index); });
  if (nodes == 0) return;
  if (vs.tree_stamp.size() < nodes) vs.tree_stamp.resize(nodes, 0u);
  if (vs.tree_stamp_value >= 0xfffffff0u) {
    std::fill(vs.tree_stamp.begin(), vs.tree_stamp.end(), 0u);
    vs.tree_stamp_value = 0;
  }
  vs.tree_stamp_value += 2;
  vs.tree_stamp_valid = true;
  vis.node_stamp = vs.tree_stamp.data();
  vis.stamp = vs.tree_stamp_value;
}

// The multi-view visitor over the frames' planes, outputs, survivor lists and coherency hints.
MultiViewVisitor make_visitor(const CullerImpl& c, std::span<StageFrame> frames) {
  MultiViewVisitor vis;
  vis.views = static_cast<int>(frames.size());
  for (std::size_t v = 0; v < frames.size(); ++v) {
    StageFrame& f = frames[v];
    vis.planes[v] = &f.frustum;
    vis.out[v] = f.objects;
    vis.scratch[v] = f.scratch;
    vis.node_hints[v] =
        c.config.plane_coherency && !f.scratch->node_hints.empty() ? f.scratch->node_hints.data() : nullptr;
    vis.object_hints[v] = c.config.plane_coherency ? f.scratch->object_hints.data() : nullptr;
  }
  vis.init_valid();
  return vis;
}

// One traversal of the configured structure for all views: marks kept objects visible and
// appends them to each view's survivors.
SharedTraversal traverse_all_views(const CullerImpl& c, ContextImpl& ctx, std::span<StageFrame> frames) {
  const auto t0 = Clock::now();
  MultiViewVisitor vis = make_visitor(c, frames);
  SharedTraversal result;
  switch (c.config.structure) {
    case CullStructure::flat:
      frustum_flat(c, ctx, vis);
      break;
    case CullStructure::graph:
      frustum_graph(c, vis, ctx.level_mask.data());
      break;
    case CullStructure::bvh:
      if (frames.size() == 1) {
        // The static tree (with plane coherency and occlusion stamps), then the moving tree.
        StageFrame& f = frames[0];
        const FlatBvhResult r =
            frustum_flat_bvh(c.spatial->flat_bvh, f.frustum, vis.node_hints[0], c.config.simd, *f.scratch,
                             f.objects, ctx.containment.data());
        const FlatBvhResult m = frustum_flat_bvh(c.spatial->moving_bvh, f.frustum, nullptr, c.config.simd,
                                                 *f.scratch, f.objects, ctx.containment.data(), false);
        vis.nodes_visited = r.nodes_visited + m.nodes_visited;
        vis.nodes_inside = r.nodes_inside + m.nodes_inside;
        result.fast_triangles_kept = r.triangles_kept + m.triangles_kept;
        break;
      }
      frustum_bvh_views(c, c.spatial->flat_bvh, vis);
      if (!c.spatial->moving_bvh.nodes.empty()) {
        // Node hints are indexed by static-tree node: the moving tree goes without.
        MultiViewVisitor moving = vis;
        for (auto& h : moving.node_hints) h = nullptr;
        frustum_bvh_views(c, c.spatial->moving_bvh, moving);
        vis.nodes_visited = moving.nodes_visited;
        vis.nodes_inside = moving.nodes_inside;
      }
      break;
    default:
      for (StageFrame& f : frames) f.scratch->tree_stamp_valid = false;
      if (frames.size() == 1) stamp_tree(c, vis, *frames[0].scratch);
      frustum_spatial(c, ctx, vis);
      break;
  }
  if (follow_motion(c, frames, vis)) result.fast_triangles_kept.reset();
  result.nodes_visited = vis.nodes_visited;
  result.nodes_inside = vis.nodes_inside;
  result.ms_per_view = ms_since(t0) / static_cast<double>(frames.size());
  return result;
}

// Object-level frustum counters of one view. Culled = total - kept, summed over the survivors
// only: a pass over every object would cost more than the hierarchical traversal at 1M objects.
void count_objects_kept(const CullerImpl& c, const StageFrame& f, const SharedTraversal& t) {
  const CullUnits& u = c.units;
  const std::size_t n = u.node.size(), nk = u.clusters.size();
  StageCounters& sc = f.stats->frustum;
  sc.objects_tested = n;
  sc.objects_culled = n - f.scratch->survivors.size();
  sc.clusters_tested = nk;
  std::uint64_t kept_triangles = 0, kept_clusters = 0;
  if (nk == 0 && t.fast_triangles_kept) {
    kept_triangles = *t.fast_triangles_kept;
  } else {
    for (const std::uint32_t o : f.scratch->survivors) {
      kept_triangles += u.triangles[o];
      kept_clusters += u.cluster_begin[o + 1] - u.cluster_begin[o];
    }
  }
  sc.triangles_tested = c.total_triangles;
  sc.triangles_culled = c.total_triangles - kept_triangles;
  sc.clusters_culled = nk - kept_clusters;
}

// Cluster-level frustum test for survivors that straddle the frustum; an object whose clusters
// are all outside is culled too.
void frustum_clusters(const CullerImpl& c, ContextImpl& ctx, StageFrame& f) {
  const CullUnits& u = c.units;
  ViewScratch& vs = *f.scratch;
  StageCounters& sc = f.stats->frustum;
  const std::size_t removed = compact_survivors(vs, [&](std::uint32_t o, bool inside) {
    const std::uint32_t k0 = u.cluster_begin[o], k1 = u.cluster_begin[o + 1];
    for (std::uint32_t k = k0; k < k1; ++k) vs.cluster_reason[k] = CullReason::visible;
    if (inside || k0 == k1) return true;
    const std::size_t nk = k1 - k0;
    for (std::size_t i = 0; i < nk; ++i) ctx.ids[i] = k0 + static_cast<std::uint32_t>(i);
    classify_aabbs_indexed(f.frustum, u.cluster_soa(), std::span<const std::uint32_t>(ctx.ids.data(), nk),
                           std::span<Containment>(ctx.containment.data(), nk), c.config.simd);
    std::size_t alive = 0;
    for (std::size_t i = 0; i < nk; ++i) {
      if (ctx.containment[i] == Containment::outside) {
        vs.cluster_reason[k0 + i] = CullReason::frustum;
        ++sc.clusters_culled;
        sc.triangles_culled += u.clusters[k0 + i].triangle_count;
      } else {
        ++alive;
      }
    }
    if (alive == 0) {
      f.objects[o] = CullReason::frustum;
      return false;
    }
    return true;
  });
  sc.objects_culled += removed;
}

}  // namespace

void run_frustum_stage(const CullerImpl& c, ContextImpl& ctx, std::span<StageFrame> frames) {
  const SharedTraversal t = traverse_all_views(c, ctx, frames);
  for (StageFrame& f : frames) {
    const auto t0 = Clock::now();
    f.stats->nodes_visited = t.nodes_visited;
    f.stats->nodes_inside = t.nodes_inside;
    count_objects_kept(c, f, t);
    if (!c.units.clusters.empty()) frustum_clusters(c, ctx, f);
    f.stats->frustum.ms = t.ms_per_view + ms_since(t0);
  }
}

}  // namespace cullkit::detail
