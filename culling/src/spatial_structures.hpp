#pragma once
// The spatial index the frustum stage traverses, shared by the build (culler_build.cpp), the
// frustum stage (frustum_stage.cpp) and inspection (culler_inspect.cpp). Internal, not installed.
#include "culler_impl.hpp"

#include <cullkit/spatial/bsp.hpp>
#include <cullkit/spatial/bvh.hpp>
#include <cullkit/spatial/kd_tree.hpp>
#include <cullkit/spatial/loose_octree.hpp>
#include <cullkit/spatial/loose_quadtree.hpp>

#include <cstdint>
#include <type_traits>
#include <variant>
#include <vector>

namespace cullkit::detail {

// The spatial index the frustum stage traverses (monostate: flat, graph or an empty scene). Every
// alternative offers frustum(visitor, QueryScratch&) over object AABBs (primitive id = object
// index), with plane masks handed down and fully-inside subtrees emitted without tests. Node
// bounds always contain the full boxes of the objects below them (KD-tree/BSP content boxes are
// unions of unclipped object boxes; loose boxes contain their objects), so a subtree rejected for
// a view holds nothing that view can see: the result is conservative, and each object is emitted
// at most once (KD-tree/BSP references are de-duplicated by the context's QueryScratch).
struct SpatialStructures {
  std::variant<std::monostate, Bvh, LooseOctree, LooseQuadtree, KdTree, Bsp> index;
  // KD-tree/BSP only: objects too large for the index (box diagonal > 1/4 of the scene's), tested
  // directly each frame. One such object (a ground plane) is referenced by nearly every leaf and
  // would make every node's content box span the scene, so no subtree could ever be rejected.
  std::vector<std::uint32_t> overflow;
  // BVH only: the single-view fast path's layout (frustum_bvh.cpp) of the static tree, built over
  // the objects that did not move recently; cull() reads only this layout.
  FlatBvh flat_bvh;
  // BVH only: the moving tree, a second, small BVH over the objects that moved recently, culled
  // beside the static one. A moving object leaves the static tree at its first move (its slot
  // there is emptied, the node boxes are left as they are: still conservative), waits in the
  // side list until the moving tree is next rebuilt, and is then refit in place there every
  // frame, so a frame's update touches only the moving tree (see the update model in
  // culler.hpp).
  FlatBvh moving_bvh;
};

// Calls f on the built index (buffer_bytes() counts it from its IndexStats), the overflow list and
// the fast-path layout's arrays.
template <class Structures, class F>
void for_each_spatial_buffer(Structures& s, F&& f) {
  std::visit(
      [&](auto& index) {
        if constexpr (!std::is_same_v<std::decay_t<decltype(index)>, std::monostate>) f(index);
      },
      s.index);
  f(s.overflow);
  s.flat_bvh.for_each_buffer(f);
  s.moving_bvh.for_each_buffer(f);
}

// Visits the built index with `visit(index)` (nothing for the empty variant).
template <class Visit>
void visit_spatial_index(const SpatialStructures& s, Visit&& visit) {
  std::visit(
      [&](const auto& index) {
        if constexpr (!std::is_same_v<std::decay_t<decltype(index)>, std::monostate>) visit(index);
      },
      s.index);
}

// Node slots of a tree the hierarchical occlusion pass can walk through its front-to-back visitor
// interface (loose octree, loose quadtree, KD-tree, BSP; node indices below this count), or 0.
template <class Index>
std::size_t ordered_tree_nodes(const Index& index) noexcept {
  if constexpr (std::is_same_v<Index, LooseOctree> || std::is_same_v<Index, LooseQuadtree>) {
    return index.allocated_nodes();
  } else if constexpr (std::is_same_v<Index, KdTree> || std::is_same_v<Index, Bsp>) {
    return index.nodes().size();
  } else {
    return 0;
  }
}

}  // namespace cullkit::detail
