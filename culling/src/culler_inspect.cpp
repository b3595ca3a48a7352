// Read-only inspection for tools: the traversed structure's nodes and the bytes the culler and a
// context hold, each summed from the one buffer list of CullerImpl / ContextImpl.
#include "culler_impl.hpp"
#include "spatial_structures.hpp"

#include <vector>

namespace cullkit {
namespace {

// Records every node the index reaches with its depth, carried in the plane mask the index hands
// from parent to children (the mask is opaque to the indices): root = all_planes -> depth 0,
// children get depth + 1. Nodes below max_depth are pruned; primitives are never emitted.
struct NodeRecorder {
  std::uint32_t max_depth;
  std::vector<StructureNode>* out;
  NodeClassification classify_node(NodeIndex, const Aabb& box, PlaneMask mask) {
    const std::uint32_t depth = mask == all_planes ? 0u : mask;
    out->push_back({box, depth});
    if (depth >= max_depth) return {Containment::outside, 0};
    return {Containment::intersecting, depth + 1u};
  }
  NodeClassification classify_primitive(PrimitiveId, const Aabb&, PlaneMask) {
    return {Containment::outside, 0};
  }
  void emit(PrimitiveId, Containment) {}
};

}  // namespace

std::size_t CullContext::capacity_bytes() const noexcept {
  return detail::listed_bytes([&](auto&& f) { impl_->for_each_buffer(f); });
}

std::size_t Culler::structure_bytes() const noexcept {
  return detail::listed_bytes([&](auto&& f) { impl_->for_each_structure_buffer(f); });
}

std::size_t Culler::memory_bytes() const noexcept {
  return detail::listed_bytes([&](auto&& f) { impl_->for_each_buffer(f); });
}

void Culler::structure_nodes(std::uint32_t max_depth, std::vector<StructureNode>& out) const {
  const detail::CullerImpl& s = *impl_;
  if (s.config.structure == CullStructure::flat) return;
  if (s.config.structure == CullStructure::graph) {
    const detail::GraphHierarchy& h = s.graph;
    for (std::size_t p = 0; p < h.skip.size(); ++p) {
      if (h.depth[p] <= max_depth && !h.sub_aabb[p].empty()) out.push_back({h.sub_aabb[p], h.depth[p]});
    }
    return;
  }
  if (s.config.structure == CullStructure::bvh) {
    // The fast-path layouts: the static tree, then the moving tree (refit as objects move);
    // preorder, depth from a stack.
    for (const detail::FlatBvh* t : {&s.spatial->flat_bvh, &s.spatial->moving_bvh}) {
      std::vector<std::pair<std::uint32_t, std::uint32_t>> stack;
      if (!t->nodes.empty()) stack.push_back({0u, 0u});
      while (!stack.empty()) {
        const auto [n, depth] = stack.back();
        stack.pop_back();
        out.push_back({t->nodes[n].box, depth});
        if (t->nodes[n].count > 0 || depth >= max_depth) continue;
        stack.push_back({t->nodes[n].first, depth + 1});
        stack.push_back({n + 1, depth + 1});
      }
    }
    return;
  }
  NodeRecorder rec{max_depth, &out};
  QueryScratch scratch;
  detail::visit_spatial_index(*s.spatial, [&](const auto& index) { index.frustum(rec, scratch); });
}

}  // namespace cullkit
