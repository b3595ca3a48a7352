#pragma once
// Statistics every spatial index reports (for tests, tuning and `cullkit info`).
#include <cstddef>

namespace cullkit {

/// Size and quality figures of a built index.
struct IndexStats {
  std::size_t primitives{0};             ///< Primitives indexed.
  std::size_t nodes{0};                  ///< Nodes (inner + leaves).
  std::size_t leaves{0};                 ///< Leaves.
  std::size_t max_depth{0};              ///< Deepest node (root = 0).
  std::size_t references{0};             ///< Primitive references stored in nodes (>= primitives when split).
  double references_per_primitive{0.0};  ///< references / primitives (1 when nothing is duplicated).
  std::size_t bytes{0};                  ///< Heap bytes owned by the index (nodes, references, bounds).
  double sah_cost{0.0};                  ///< Surface-area-heuristic cost, sum over nodes of
                                         ///< area(node)/area(root) * (c_trav for inner, c_isect * refs for
                                         ///< leaves), c_trav = 1, c_isect = 1.
};

}  // namespace cullkit
