#pragma once
// The frustum-stage visitor shared by every traversed structure (spatial indices through their
// FrustumVisitor interface, the scene graph through the preorder scan in frustum_stage.cpp). It culls up
// to Culler::max_views views in one traversal: the 32-bit plane mask holds 8 bits per view, bits
// 0..5 the view's planes still to test and bit 7 "the view still sees this subtree". A node is
// outside only when every view rejects it and inside only when it is inside every live view.
// The emit() that follows a classify call uses that call's live/inside view sets (the interface
// emits right after the classification that decided it).
#include "culler_impl.hpp"

namespace cullkit::detail {

struct MultiViewVisitor {
  int views{1};
  const PlaneSet* planes[Culler::max_views]{};
  CoherencyHint* node_hints[Culler::max_views]{};    // per node, or null
  CoherencyHint* object_hints[Culler::max_views]{};  // per object, or null
  CullReason* out[Culler::max_views]{};
  ViewScratch* scratch[Culler::max_views]{};
  PlaneMask valid{0};
  std::uint32_t last_alive{0};
  std::uint32_t last_inside{0};
  std::uint64_t nodes_visited{0};
  std::uint64_t nodes_inside{0};
  // Single view: per node index, stamp + 1 (outside) or stamp (intersecting or inside) for the
  // hierarchical occlusion pass (ViewScratch::tree_stamp); null = not recorded.
  std::uint32_t* node_stamp{nullptr};
  std::uint32_t stamp{0};

  static constexpr PlaneMask alive_bit = 0x80u;
  static constexpr PlaneMask plane_bits = 0x3fu;

  void init_valid() noexcept {
    valid = 0;
    for (int v = 0; v < views; ++v) valid |= (alive_bit | plane_bits) << (8 * v);
  }

  template <class B>
  NodeClassification classify(const B& bounds, PlaneMask mask, CoherencyHint* const* hints,
                              std::uint32_t index) noexcept {
    mask &= valid;
    PlaneMask out_mask = 0;
    std::uint32_t alive = 0, inside = 0;
    for (int v = 0; v < views; ++v) {
      const PlaneMask sub = (mask >> (8 * v)) & 0xffu;
      if ((sub & alive_bit) == 0) continue;
      PlaneMask pm = sub & plane_bits & planes[v]->full_mask();
      if (pm == 0) {
        out_mask |= alive_bit << (8 * v);
        alive |= 1u << v;
        inside |= 1u << v;
        continue;
      }
      CoherencyHint* h = hints[v] != nullptr ? hints[v] + index : nullptr;
      const Containment c = cullkit::classify(*planes[v], bounds, pm, h);
      if (c == Containment::outside) continue;
      out_mask |= (alive_bit | pm) << (8 * v);
      alive |= 1u << v;
      if (c == Containment::inside) inside |= 1u << v;
    }
    last_alive = alive;
    last_inside = inside;
    if (alive == 0) return {Containment::outside, 0};
    if (inside == alive) return {Containment::inside, out_mask};
    return {Containment::intersecting, out_mask};
  }

  template <class B>
  NodeClassification classify_node(NodeIndex node, const B& bounds, PlaneMask mask) noexcept {
    ++nodes_visited;
    const NodeClassification c = classify(bounds, mask, node_hints, node);
    if (c.containment == Containment::inside) ++nodes_inside;
    if (node_stamp != nullptr) {
      node_stamp[node] = stamp + (c.containment == Containment::outside ? 1u : 0u);
    }
    return c;
  }
  template <class B>
  NodeClassification classify_primitive(PrimitiveId id, const B& bounds, PlaneMask mask) noexcept {
    return classify(bounds, mask, object_hints, id);
  }
  // Members are read into locals first: the stores go through byte pointers (CullReason,
  // uint8_t), which may alias the visitor, so the compiler would reload them after every store
  // once the visitor is passed to an out-of-line traversal.
  void emit(PrimitiveId id, Containment) noexcept {
    const std::uint32_t inside = last_inside;
    for (std::uint32_t a = last_alive; a != 0; a &= a - 1u) {
      const int v = __builtin_ctz(a);
      CullReason* const o = out[v];
      ViewScratch& vs = *scratch[v];
      o[id] = CullReason::visible;
      vs.survivors.push_back(id);  // capacity reserved: never reallocates
      vs.survivor_inside.push_back(static_cast<std::uint8_t>((inside >> v) & 1u));
    }
  }
};

}  // namespace cullkit::detail
