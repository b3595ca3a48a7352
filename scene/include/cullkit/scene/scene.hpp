#pragma once
// A loaded or generated scene: graph, meshes, cameras, portal cells and load warnings.
#include <cullkit/scene/animation.hpp>
#include <cullkit/scene/camera_desc.hpp>
#include <cullkit/scene/cells.hpp>
#include <cullkit/scene/mesh.hpp>
#include <cullkit/scene/scene_graph.hpp>

#include <string>
#include <vector>

namespace cullkit {

/// Everything culling needs from a scene. Mesh instances are the graph nodes with a mesh.
struct Scene {
  SceneGraph graph;                    ///< Nodes, transforms, bounding-volume hierarchy.
  std::vector<Mesh> meshes;            ///< Meshes; graph mesh index i refers to meshes[i].
  std::vector<CameraDesc> cameras;     ///< Cameras found in the file.
  std::vector<Cell> cells;             ///< Portal cells (may be empty).
  std::vector<Portal> portals;         ///< Portals between cells.
  std::vector<std::string> warnings;   ///< Non-fatal problems found while loading.
  SceneAnimation animation;            ///< glTF animations, skins and morph targets (animation.hpp).

  /// Adds a mesh (computes its local bounds and topology flags) and returns its index.
  std::int32_t add_mesh(Mesh mesh);
  /// Ids of all nodes carrying a mesh, in node order (the culling objects).
  [[nodiscard]] std::vector<NodeId> mesh_instances() const;
};

/// Counts reported by `cullkit info`. Counts of the file's own nodes and meshes: the root nodes and
/// mesh copies that deformed instances get (animation.hpp) are not counted.
struct SceneStats {
  std::size_t nodes{0};            ///< All nodes.
  std::size_t mesh_nodes{0};       ///< Nodes with a mesh (instances included).
  std::size_t meshes{0};           ///< Meshes.
  std::size_t primitives{0};       ///< Primitives over the meshes array.
  std::size_t vertices{0};         ///< Vertices over the meshes array.
  std::size_t mesh_triangles{0};   ///< Triangles over the meshes array.
  std::size_t scene_triangles{0};  ///< Triangles over every mesh instance.
  Aabb bounds;                     ///< Exact world box of all instanced vertices.
  std::size_t closed_meshes{0};    ///< Meshes whose primitives are all closed.
};

/// Computes the statistics (the world box transforms every vertex: exact, O(scene vertices)).
[[nodiscard]] SceneStats compute_stats(const Scene& scene);

}  // namespace cullkit
