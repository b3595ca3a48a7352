// Private: the split-mode geometry BSP builder (bsp_fragments.cpp), called by Bsp::build when
// BspConfig::split_triangles is set.
#pragma once
#include <cullkit/spatial/bsp.hpp>

namespace cullkit {

/// Builds `bsp` (config, bounds and ids already filled from `mesh`) cutting straddling triangles.
struct BspFragmentBuilder {
  struct Work;  // the builder state (a member, so it shares the friend access to Bsp)
  /// Fills nodes, references, fragments and the per-triangle counts of `bsp`.
  static void build(Bsp& bsp, const TriangleMeshView& mesh);
};

}  // namespace cullkit
