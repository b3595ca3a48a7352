#pragma once
// Cells and portals for portal culling. Conventions for glTF are in docs/portals.md:
//   node extras {"cullkit_cell": "name"}: the node's subtree belongs to that cell; the cell's
//   bounds are the subtree's bounds unless extras give "cullkit_cell_min"/"cullkit_cell_max".
//   node extras {"cullkit_portal": ["cellA", "cellB"]}: the node's mesh (or an explicit
//   "cullkit_portal_quad": [[x,y,z] x4], in node space) is the portal polygon.
#include <cullkit/scene/aabb.hpp>
#include <cullkit/scene/scene_graph.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace cullkit {

/// A convex region of space (a room) with the nodes that lie in it.
struct Cell {
  std::string name;            ///< Name.
  Aabb bounds;                 ///< World-space region of the cell (used for point location).
  std::vector<NodeId> nodes;   ///< Mesh nodes that belong to this cell.
};

/// A convex planar polygon joining two cells.
struct Portal {
  std::vector<glm::vec3> polygon;  ///< World-space convex polygon, 3+ vertices, in order.
  std::uint32_t cells[2]{0, 0};    ///< The two cells it joins (indices into Scene::cells).
};

}  // namespace cullkit
