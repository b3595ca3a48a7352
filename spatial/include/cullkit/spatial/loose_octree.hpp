#pragma once
// Loose octree: the 3D loose tree (see loose_tree.hpp for the structure, update model and costs).
#include <cullkit/spatial/loose_tree.hpp>

namespace cullkit {

/// Loose octree over 3D boxes (looseness 2 by default; insert/remove/move in O(depth)).
using LooseOctree = LooseTree<3>;

}  // namespace cullkit
