// Private to the BSP builders (plain and split mode): the steps they share. Candidate planes
// along the axes, the cheapest-candidate choice of the cost heuristic, and the concatenation of
// the chunks their parallel recursion builds (flat preorder arrays, or one node whose two
// children are child chunks) into the Bsp in preorder.
#pragma once
#include <cullkit/spatial/bsp.hpp>
#include <cullkit/spatial/build_error.hpp>
#include <cullkit/spatial/primitive.hpp>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace cullkit {

namespace detail {

// Appends the three axis planes through the median of `centres` (when there are two or more):
// spatially compact cells (what ray traversal needs) where the primitives' own planes only make
// slivers.
inline void append_median_axis_planes(const std::vector<glm::vec3>& centres, std::vector<Plane>& out) {
  if (centres.size() < 2) return;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<float> c(centres.size());
    for (std::size_t i = 0; i < centres.size(); ++i) c[i] = centres[i][axis];
    std::nth_element(c.begin(), c.begin() + static_cast<std::ptrdiff_t>(c.size() / 2), c.end());
    glm::vec3 nrm(0.0f);
    nrm[axis] = 1.0f;
    out.push_back(Plane{nrm, -c[c.size() / 2]});
  }
}

// The cheapest of `planes` for n primitives: count(c, counts) fills the front, back, on and
// straddling counts of plane c and returns false to reject it; cost = split_weight * straddling
// + balance_weight * |front - back|, and a plane that leaves all n on one side makes no progress.
// The first in candidate order wins among equal costs; candidates are counted in parallel above
// parallel_threshold primitives (the result does not depend on it). False when none qualifies.
template <class Count>
bool choose_cheapest_plane(const std::vector<Plane>& planes, std::size_t n, const BspConfig& cfg,
                           std::size_t parallel_threshold, Count&& count, Plane& best_plane,
                           std::array<std::size_t, 4>& best_counts) {
  std::vector<float> cost(planes.size(), std::numeric_limits<float>::infinity());
  std::vector<std::array<std::size_t, 4>> side_counts(planes.size());
  auto evaluate = [&](std::size_t c) {
    std::array<std::size_t, 4>& counts = side_counts[c];
    counts = {0, 0, 0, 0};
    if (!count(c, counts)) return;
    const std::size_t front = counts[0] + counts[3];
    const std::size_t back = counts[1] + counts[3];
    if (front >= n || back >= n) return;  // no progress
    cost[c] = cfg.split_weight * static_cast<float>(counts[3]) +
              cfg.balance_weight * std::abs(static_cast<float>(counts[0]) - static_cast<float>(counts[1]));
  };
  if (n >= parallel_threshold) {
    tbb::parallel_for(std::size_t{0}, planes.size(), evaluate);
  } else {
    for (std::size_t c = 0; c < planes.size(); ++c) evaluate(c);
  }
  float best = std::numeric_limits<float>::infinity();
  for (std::size_t c = 0; c < planes.size(); ++c) {
    if (cost[c] < best) {
      best = cost[c];
      best_plane = planes[c];
      best_counts = side_counts[c];
    }
  }
  return std::isfinite(best);
}

}  // namespace detail

struct BspChunkStitch {
  // Appends `chunk` and its child chunks to `bsp` in preorder: the chunk's nodes with reference
  // indices rebased by the references already stored and, for a flat chunk (no child chunks),
  // child indices by the nodes already stored; their content boxes and depths; then
  // payload(parts), which appends the chunk's references (count_refs(parts) of them, `what` in
  // the overflow message) and whatever rides with them. Each chunk's parts are freed once
  // stored, so peak memory stays near one copy of the tree.
  template <class Chunk, class CountRefs, class Payload>
  static void append(Bsp& bsp, Chunk& chunk, const char* what, CountRefs&& count_refs, Payload&& payload) {
    auto& p = chunk.parts;
    const std::size_t node_base = bsp.nodes_.size();
    const std::size_t ref_base = bsp.refs_.size();
    if (node_base + p.nodes.size() >= BspNode::none) throw SpatialBuildError("Bsp: more than 2^32 - 2 nodes");
    if (ref_base + count_refs(p) > max_index_primitives) {
      throw SpatialBuildError("Bsp: more than " + std::to_string(max_index_primitives) + " " + what);
    }
    for (BspNode node : p.nodes) {
      node.first += static_cast<std::uint32_t>(ref_base);
      if (!node.leaf() && chunk.front == nullptr) {
        node.front += static_cast<std::uint32_t>(node_base);
        node.back += static_cast<std::uint32_t>(node_base);
      }
      bsp.nodes_.push_back(node);
    }
    bsp.content_.insert(bsp.content_.end(), p.content.begin(), p.content.end());
    bsp.depth_.insert(bsp.depth_.end(), p.depth.begin(), p.depth.end());
    payload(p);
    p = {};
    if (chunk.front == nullptr) return;
    bsp.nodes_[node_base].front = static_cast<std::uint32_t>(bsp.nodes_.size());
    append(bsp, *chunk.front, what, count_refs, payload);
    chunk.front.reset();
    bsp.nodes_[node_base].back = static_cast<std::uint32_t>(bsp.nodes_.size());
    append(bsp, *chunk.back, what, count_refs, payload);
    chunk.back.reset();
  }
};

}  // namespace cullkit
