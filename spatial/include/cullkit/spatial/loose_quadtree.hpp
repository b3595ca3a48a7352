#pragma once
// Loose quadtree over the ground plane (x/z, y up): the 2D loose tree of loose_tree.hpp. Node
// boxes take their y range from the objects below them, so 3D queries stay exact.
#include <cullkit/spatial/loose_tree.hpp>

namespace cullkit {

/// Loose quadtree for outdoor and terrain scenes (looseness 2 by default).
using LooseQuadtree = LooseTree<2>;

}  // namespace cullkit
