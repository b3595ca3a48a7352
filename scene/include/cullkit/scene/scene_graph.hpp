#pragma once
// Scene graph in flat arrays (structure of arrays). Invariant: a node's parent has a smaller
// index than the node, so one forward sweep updates world transforms and one backward sweep
// refits subtree bounds.
//
// Update model (for moving objects): set_local() marks a node dirty. update() then
//  1. recomputes world transforms of dirty nodes and their descendants only,
//  2. recomputes world-space own bounds of those nodes, and
//  3. refits subtree bounds of those nodes and their ancestors only.
// Between set_local() and update(), world data is stale. Queries are const and thread-safe.
#include <cullkit/scene/bounds.hpp>
#include <cullkit/scene/shared_revision.hpp>
#include <cullkit/scene/transform.hpp>

#include <glm/glm.hpp>

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace cullkit {

/// Index of a node in a SceneGraph.
using NodeId = std::uint32_t;
/// No node (the parent of a root).
inline constexpr NodeId invalid_node = 0xffffffffu;
/// No mesh attached.
inline constexpr std::int32_t no_mesh = -1;

/// Nodes with parent links, local and world transforms, an optional mesh, and the sphere/AABB/OBB
/// hierarchy: per node the volumes of its own geometry and of its whole subtree, in world space.
class SceneGraph {
 public:
  /// Registers the local-space bounds of a mesh; returns the mesh index nodes refer to.
  std::int32_t add_mesh_bounds(const BoundingVolumes& local_bounds);
  /// Replaces the local-space bounds of mesh `mesh` (marks its instances dirty).
  void set_mesh_bounds(std::int32_t mesh, const BoundingVolumes& local_bounds);
  /// Adds a node; `parent` must be invalid_node or an existing node. Returns its id.
  NodeId add_node(NodeId parent, std::string_view name, const LocalTransform& local,
                  std::int32_t mesh = no_mesh);
  /// Attaches mesh `mesh` (or no_mesh) to an existing node; a structural change like add_node().
  void set_mesh(NodeId node, std::int32_t mesh);
  /// Reserves storage for n nodes.
  void reserve(std::size_t n);
  /// Sets a node's local transform and marks it dirty.
  void set_local(NodeId node, const LocalTransform& local);
  /// Brings world transforms and bounds up to date (see the update model above).
  void update();
  /// Forces a full recomputation of every node.
  void update_all();

  /// Number of nodes.
  [[nodiscard]] std::size_t size() const noexcept { return parent_.size(); }
  /// Number of registered meshes.
  [[nodiscard]] std::size_t mesh_count() const noexcept { return mesh_bounds_.size(); }
  /// Parent of a node, invalid_node for roots.
  [[nodiscard]] NodeId parent(NodeId n) const noexcept { return parent_[n]; }
  /// First child, or invalid_node.
  [[nodiscard]] NodeId first_child(NodeId n) const noexcept { return first_child_[n]; }
  /// Next sibling, or invalid_node.
  [[nodiscard]] NodeId next_sibling(NodeId n) const noexcept { return next_sibling_[n]; }
  /// Node name (empty when none was given; unnamed nodes store no string).
  [[nodiscard]] const std::string& name(NodeId n) const noexcept { return names_[name_index_[n]]; }
  /// Mesh index or no_mesh.
  [[nodiscard]] std::int32_t mesh(NodeId n) const noexcept { return mesh_[n]; }
  /// Local transform.
  [[nodiscard]] const LocalTransform& local(NodeId n) const noexcept { return local_[n]; }
  /// World transform (parent world * local), valid after update().
  [[nodiscard]] const glm::mat4& world(NodeId n) const noexcept { return world_[n]; }
  /// World-space volumes of the node's own mesh (empty without a mesh).
  [[nodiscard]] const BoundingVolumes& own_bounds(NodeId n) const noexcept { return own_bounds_[n]; }
  /// World-space volumes of the node's subtree (own geometry and all descendants).
  [[nodiscard]] const BoundingVolumes& subtree_bounds(NodeId n) const noexcept { return subtree_bounds_[n]; }
  /// Local-space bounds of a mesh.
  [[nodiscard]] const BoundingVolumes& mesh_bounds(std::int32_t mesh) const noexcept {
    return mesh_bounds_[static_cast<std::size_t>(mesh)];
  }
  /// Parent array (flat, for SoA traversal).
  [[nodiscard]] std::span<const NodeId> parents() const noexcept { return parent_; }
  /// Mesh index array.
  [[nodiscard]] std::span<const std::int32_t> meshes() const noexcept { return mesh_; }
  /// World matrices array.
  [[nodiscard]] std::span<const glm::mat4> world_transforms() const noexcept { return world_; }
  /// Depth of the deepest node (roots have depth 0); 0 for an empty graph.
  [[nodiscard]] std::size_t depth() const noexcept;
  /// Nodes recomputed by the last update() (for tests and statistics).
  [[nodiscard]] std::size_t last_update_count() const noexcept { return last_update_count_; }
  /// Nodes whose subtree bounds the last update() refitted (changed nodes and their ancestors).
  [[nodiscard]] std::size_t last_refit_count() const noexcept { return last_refit_count_; }
  /// True when set_local()/add_node() happened since the last update().
  [[nodiscard]] bool needs_update() const noexcept { return !dirty_list_.empty(); }
  /// The first node passed to set_local()/add_node() (or whose mesh bounds changed) since the
  /// last update(), or invalid_node when none is waiting.
  [[nodiscard]] NodeId first_dirty_node() const noexcept;
  /// Structural revision: advanced by add_node() and set_mesh_bounds() (not by set_local() or
  /// update()), and when the graph is assigned over. A Culler observes it to refuse culling a
  /// graph that gained nodes after its build (CullStatus::scene_changed).
  [[nodiscard]] const SharedRevision& structure_revision() const noexcept { return structure_revision_; }
  /// Heap bytes the graph holds (capacities of its arrays and long names).
  [[nodiscard]] std::size_t capacity_bytes() const noexcept;

 private:
  std::vector<NodeId> parent_, first_child_, last_child_, next_sibling_;
  void recompute_node(NodeId n);
  void refit_node(NodeId n);
  void mark_dirty(NodeId n);

  std::vector<std::uint32_t> name_index_;  // into names_; 0 = the empty name (no allocation)
  std::vector<std::string> names_{std::string()};
  std::vector<std::int32_t> mesh_;
  std::vector<LocalTransform> local_;
  std::vector<glm::mat4> world_;
  std::vector<BoundingVolumes> own_bounds_, subtree_bounds_;
  std::vector<BoundingVolumes> mesh_bounds_;
  std::vector<std::uint8_t> dirty_;  // 0 clean, 1 waiting for update(); other values inside it
  std::vector<NodeId> dirty_list_;   // nodes passed to set_local()/add_node() since update()
  std::vector<NodeId> refit_list_;   // scratch: nodes whose subtree bounds need refitting
  std::size_t last_update_count_{0};
  std::size_t last_refit_count_{0};
  SharedRevision structure_revision_;  // see structure_revision()
};

}  // namespace cullkit
