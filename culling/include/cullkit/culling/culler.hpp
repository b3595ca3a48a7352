#pragma once
// The culling pipeline. A Culler is built once from a Scene (objects = mesh instances; large
// primitives split into clusters) and then culls views: stages frustum -> portal -> cluster
// backface -> occlusion, as configured. Results go into caller-owned buffers: one CullReason per
// object and per cluster. cull() is const and thread-safe; all per-frame scratch lives in a
// CullContext (one per thread or view), which allocates nothing after its first frame.
//
// Conservativeness (default modes): a unit is culled only when no point of it can be seen from
// the eye through the viewport beyond the near plane: frustum classification with rounding
// slack, portal frusta that only ever widen on degenerate cases, backface culling only for
// closed consistently oriented single-sided primitives whose bounds lie in front of the near
// plane, occlusion against inner-conservative occluder depth with outer-conservative occludee
// rectangles. Only OcclusionConfig::fragment_threshold > 0 breaks this (opt-in).
//
// Ownership and lifetime: Culler::build copies everything cull() reads (object and cluster
// bounds, the structures, the portal graph and, when the occlusion stage is configured, the
// graph's world matrices and the mesh triangles it draws occluders with), so the Scene may be
// moved, changed or destroyed after build without affecting a cull: the results describe the
// scene as it was at build plus the changes made through the object API below, never a mix.
// Later changes to the Scene itself are not seen: an engine moving scene nodes passes their new
// world matrices to set_world() (one object per mesh node, object_of_node()). A graph that
// gained nodes (or whose mesh bounds changed) after build makes cull() return
// CullStatus::scene_changed instead of silently leaving the new nodes out (the Culler observes
// SceneGraph::structure_revision(), not the graph itself).
//
// Engine objects and the update model. Objects come from Culler::build(scene) (one per mesh
// node, ids in node order) or from add_object() on any Culler (Culler::create() makes an empty
// one; no Scene needed). Each has a local box and a world matrix; its world box is
// transform(local box, matrix), the rule SceneGraph uses, so a moved object is culled exactly as
// a Culler freshly built over the same objects would cull it. Per frame, on the thread that owns
// the Culler and while no cull() runs: set_world(), add_object() and remove_object() only record
// the change (O(1): set_world() computes the new world box there, where it reads the local box
// to check the matrix, so update() touches no per-id matrix); update() applies every recorded
// change to the configured structure; then cull() may run on any threads. While changes wait for
// update(), cull() returns CullStatus::update_pending: never a stale answer. What update() does,
// on the calling thread (a rebuild's binned-SAH build also uses TBB's worker threads; see the BVH
// for the background rebuild):
// - every moved object: its world box written; its clusters' boxes
//   and spheres transformed from the mesh's shared local ones (conservative under any affine
//   matrix, mirroring included); their normal cones transformed when the matrix is a
//   similarity (rotation, uniform scale, mirroring), otherwise disabled (the cluster is not
//   backface-culled until a similarity matrix is set again); an object that moves leaves its
//   portal cell (tested by the frustum stage only: conservative).
// - flat: its SoA box rewritten; nothing more.
// - BVH: two trees culled side by side. The static tree is built over every live object and
//   refit every update that moved or removed one of its objects: moved objects stay in their
//   leaf slot (update() writes the new box into the slot's leaf-order copy and flags its leaf;
//   the refit then recomputes only the flagged leaves, with their slots' fast-path boxes, and
//   every inner node box bottom-up, O(flagged leaves + inner nodes)), removed ones empty theirs.
//   Movers are not split off into a tree of their own: one spread over the scene costs about
//   half a fresh tree in SAH terms (1.6x in total), while the refit tree stays near 1.2x after
//   1,000 frames of 10% motion.
//   Objects added after the build wait in a side list tested one by one and then in the moving
//   tree, a small BVH refit the same way; it is rebuilt (binned SAH over its objects and the side
//   list) when its SAH cost exceeds bvh_rebuild_factor (1.3) times its cost right after its last
//   build, when the side list exceeds max(64, moving objects / 8) or its emptied slots max(64, its
//   objects / 8). Both trees are rebuilt into one static tree when the static tree's SAH cost
//   exceeds bvh_rebuild_factor times its cost right after its build, when its emptied slots exceed
//   max(64, its slots / 16), or at a moving-tree rebuild when more than half its objects, and more
//   than objects / 64, have not moved for 64 updates. Removed ids are reusable at once (their slot
//   is empty). Rebuilds run inside update() unless CullerConfig::background_rebuild is set:
//   then a full rebuild starts on a worker thread owned by the Culler (one std::thread per
//   rebuild, joined at the swap or by the destructor) over a snapshot of every live object's box
//   taken in update() (O(objects) copying there), and update() keeps refitting and culling the
//   current trees until the worker is done. The first update() after that swaps the new tree in:
//   objects moved since the snapshot are marked and refit to their current boxes in the same
//   update, objects removed since are emptied from it (their ids are not handed out again until
//   then), objects added since join the side list. The worker reads only its snapshot and writes
//   only its result, handed over through an atomic flag (release / acquire): cull() never sees
//   it, and nothing else is shared. UpdateStats::rebuild_in_flight reports it; rebuilt is set by
//   the update that swaps. Moving-tree rebuilds (added objects only) stay synchronous.
// - loose octree / quadtree: move, insert and remove per object, O(depth) each (a move that
//   stays in its cell writes the box only); rebuilt once more than max(64, objects / 16) are
//   outside the root's loose box.
// - KD-tree, BSP: built once; an object moved or added after their build is detached: the
//   tree's entry for it is ignored and the object is tested in the side list beside the tree.
//   Rebuilt over every object once more than objects / 4 are detached (a scene whose same 10%
//   move every frame never rebuilds).
// - graph: like the KD-tree, but never rebuilt (its hierarchy is the scene's).
// Allocation: set_world() and update() over moves allocate nothing, except a rebuild (and a
// repeated set_world() of one id past the pending list's capacity of one per id). add_object()
// appends to per-object arrays, so it allocates when the id count passes their capacity
// (reserve_objects() sets it up front) and a context grows on its first cull() after adds or a
// rebuild. Ids: a removed id is handed out again by a later add_object() once no structure
// refers to it (at once for flat, BVH and loose trees, after the next rebuild for KD-tree, BSP;
// never for graph).
//
// Generations: every build takes a new number from one process-wide atomic counter (the only
// global state); make_context() copies it into the context, and cull() refuses a context whose
// number differs (CullStatus::context_mismatch): a context of another Culler, or of an older
// build that happened to live at the same address, is always refused. Moving a Culler keeps
// its generation, so its contexts stay valid.
//
// Input checks at build (std::invalid_argument naming the node, mesh or setting): a graph that
// needs SceneGraph::update(), a node whose mesh index has no Scene::meshes entry, non-finite
// world matrices, bounds or vertex positions, indices out of range. They run before any mesh
// reaches meshoptimizer.
#include <cullkit/culling/cull_config.hpp>
#include <cullkit/culling/cull_stats.hpp>
#include <cullkit/culling/object_desc.hpp>
#include <cullkit/culling/view.hpp>
#include <cullkit/scene/scene.hpp>

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace cullkit {

/// Caller-owned per-object and per-cluster results of one view.
struct CullOutputs {
  std::span<CullReason> objects;   ///< One per object (size >= Culler::object_count()).
  std::span<CullReason> clusters;  ///< One per cluster, or empty to skip cluster results.
  /// Optional: the visible objects' indices (exactly those with objects[i] == visible, in no
  /// particular order), or empty to skip. Size >= Culler::object_count() when given.
  std::span<std::uint32_t> visible_ids{};
  /// Optional: receives how many entries of visible_ids were written (null to skip).
  std::size_t* visible_count{nullptr};
};

/// Status of a cull() call (hot path: no exceptions).
enum class CullStatus : std::uint8_t {
  ok = 0,            ///< Results written.
  invalid_view,      ///< Non-finite matrix or eye, or non-positive viewport.
  output_too_small,  ///< An output span is shorter than the unit count.
  context_mismatch,  ///< The context was made by another Culler or an older build (generation).
  too_many_views,    ///< More than max_views views in one cull_views() call.
  scene_changed,     ///< The scene graph gained nodes (or mesh bounds) after build: rebuild.
  update_pending,    ///< Objects were moved, added or removed since the last update().
};

/// Human-readable name of a status.
[[nodiscard]] const char* to_string(CullStatus status) noexcept;
/// Name of a cull reason ("visible", "frustum", ...).
[[nodiscard]] const char* to_string(CullReason reason) noexcept;
/// Name of a structure ("flat", "graph", "octree", ...).
[[nodiscard]] const char* to_string(CullStructure structure) noexcept;
/// Parses a structure name; false when unknown.
[[nodiscard]] bool parse_structure(const char* name, CullStructure& out) noexcept;

/// One cluster of a primitive: a meshlet of up to ClusterConfig::max_triangles triangles.
struct ClusterInfo {
  std::uint32_t object{0};          ///< Owning object index.
  std::uint32_t primitive{0};       ///< Primitive index inside the object's mesh.
  std::uint32_t triangle_count{0};  ///< Triangles in the cluster.
  Sphere sphere;                    ///< World-space bounding sphere.
  Aabb aabb;                        ///< World-space box.
  glm::vec3 cone_apex{0.0f};        ///< World-space normal-cone apex.
  glm::vec3 cone_axis{0.0f};        ///< World-space unit cone axis (mean outward normal).
  float cone_cutoff{1.0f};          ///< cos of the cone half-angle; >= 1 = cannot cull.
  bool backface_safe{false};        ///< The primitive is closed, oriented and single-sided.
  bool solid{false};                ///< The primitive is closed and oriented (either sidedness).
};

class Culler;

/// One node of the structure the frustum stage traverses (for visualisation and inspection).
struct StructureNode {
  Aabb box;                ///< The node volume's box as the frustum stage tests it (world units).
  std::uint32_t depth{0};  ///< Depth below the root (root = 0).
};

/// Per-view scratch of a Culler: traversal stacks, coherency hints, occlusion buffers, portal
/// frusta, sort keys, last frame's visible set. Made by Culler::make_context(); not shared
/// between threads; movable.
class CullContext {
 public:
  CullContext();
  CullContext(CullContext&&) noexcept;
  CullContext& operator=(CullContext&&) noexcept;
  ~CullContext();
  /// Bytes of scratch held (capacity), for checking that frames after the first do not grow it.
  [[nodiscard]] std::size_t capacity_bytes() const noexcept;
  /// Farthest-depth occlusion buffer of the last frame (view depth w per pixel, +inf = empty),
  /// row-major, occlusion width x height; empty when occlusion did not run.
  [[nodiscard]] std::span<const float> occlusion_depth() const noexcept;
  /// Objects drawn whole as occluders by the last occlusion run (draw order; empty when the stage
  /// did not run).
  [[nodiscard]] std::span<const std::uint32_t> occluder_objects() const noexcept;
  /// Clusters drawn as occluders by the last occlusion run (draw order).
  [[nodiscard]] std::span<const std::uint32_t> occluder_clusters() const noexcept;

 private:
  friend class Culler;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The culling pipeline over one scene.
class Culler {
 public:
  static constexpr int max_views = 4;  ///< Views per cull_views() call (8 mask bits each).

  /// Builds objects, clusters and the configured structure from a snapshot of `scene` (copied:
  /// the scene need not outlive the culler; see "Ownership and lifetime" above). Throws
  /// std::invalid_argument on a bad configuration (e.g. cluster sizes outside meshoptimizer's
  /// limits, occlusion size outside [16, 4096]) or bad input (a graph needing update(), a missing
  /// mesh, non-finite matrices, bounds or positions, indices out of range), naming the node or
  /// mesh and the problem.
  [[nodiscard]] static Culler build(const Scene& scene, const CullerConfig& config);
  /// An empty culler for objects added with add_object() (no Scene). Throws
  /// std::invalid_argument on a bad configuration, as build() does.
  [[nodiscard]] static Culler create(const CullerConfig& config);

  /// SAH cost growth past which update() rebuilds the BVH's moving tree (see the update model).
  static constexpr double bvh_rebuild_factor = 1.3;
  /// Registers an object (see ObjectDesc); `id` receives its stable id. Takes effect at the next
  /// update(). Objects added this way are one unit each (never clustered).
  [[nodiscard]] ObjectStatus add_object(const ObjectDesc& desc, ObjectId& id);
  /// Removes a live object (takes effect at the next update(); its result is then `frustum`).
  [[nodiscard]] ObjectStatus remove_object(ObjectId id);
  /// Gives a live object a new local-to-world matrix (takes effect at the next update()).
  [[nodiscard]] ObjectStatus set_world(ObjectId id, const glm::mat4& world);
  /// set_world(ids[i], worlds[i]) for every i, fetching the per-id entries a few ids ahead (the
  /// per-id arrays are larger than the caches, so one call per id waits on each miss in turn).
  /// Returns ok, or the status of the first pair refused (the others are still applied);
  /// invalid_id when the spans' sizes differ (nothing applied).
  [[nodiscard]] ObjectStatus set_worlds(std::span<const ObjectId> ids, std::span<const glm::mat4> worlds);
  /// Applies every change recorded since the last update() to the structures: the per-frame
  /// entry point between an engine's simulation and its cull() calls (see the update model).
  UpdateStats update();
  /// Makes room for `objects` ids in total, so that add_object() does not allocate below it.
  void reserve_objects(std::size_t objects);
  /// True when `id` is a live object (added or built, not removed).
  [[nodiscard]] bool is_live(ObjectId id) const noexcept;
  /// Current local-to-world matrix of object i (as last set; identity for a removed id).
  [[nodiscard]] const glm::mat4& object_world(ObjectId object) const noexcept;

  Culler(Culler&&) noexcept;
  Culler& operator=(Culler&&) noexcept;
  ~Culler();

  /// A context sized for this culler, carrying its generation (allocations happen here and on
  /// the first frame only).
  [[nodiscard]] CullContext make_context() const;
  /// Culls one view. Writes every object's (and cluster's, if requested) reason; `stats` may be
  /// null. Thread-safe with distinct contexts.
  [[nodiscard]] CullStatus cull(const View& view, CullContext& context, const CullOutputs& outputs,
                                CullStats* stats = nullptr) const;
  /// Culls several views (main camera + shadow cascades, say) with one traversal of the
  /// hierarchy for the frustum stage (per-view plane masks); the other stages then run per view.
  /// views.size() <= max_views, outputs.size() == views.size(); stats empty or views.size().
  [[nodiscard]] CullStatus cull_views(std::span<const View> views, CullContext& context,
                                      std::span<const CullOutputs> outputs,
                                      std::span<CullStats> stats = {}) const;

  /// Configuration it was built with.
  [[nodiscard]] const CullerConfig& config() const noexcept;
  /// Number of object ids (mesh instances in node order, then added objects; removed ids count
  /// until reused): output spans need this many entries.
  [[nodiscard]] std::size_t object_count() const noexcept;
  /// Number of clusters over all objects (0 when clustering is off or no mesh is large).
  [[nodiscard]] std::size_t cluster_count() const noexcept;
  /// Scene node of object i (invalid_node for objects added with add_object()).
  [[nodiscard]] NodeId object_node(std::uint32_t object) const noexcept;
  /// Object index of a node, or 0xffffffff when the node carries no mesh.
  [[nodiscard]] std::uint32_t object_of_node(NodeId node) const noexcept;
  /// Triangles of object i (over its primitives).
  [[nodiscard]] std::uint32_t object_triangles(std::uint32_t object) const noexcept;
  /// World AABB of object i as of the last update() (empty for a removed id).
  [[nodiscard]] const Aabb& object_bounds(std::uint32_t object) const noexcept;
  /// Clusters of object i: [first, first + count) (count 0 = the object is one unit).
  [[nodiscard]] std::pair<std::uint32_t, std::uint32_t> object_clusters(std::uint32_t object) const noexcept;
  /// Cluster data.
  [[nodiscard]] const ClusterInfo& cluster(std::uint32_t cluster) const noexcept;
  /// Cluster containing a triangle of an object's primitive, or 0xffffffff when the object is
  /// not clustered (the visibility oracle uses this to attribute pixels).
  [[nodiscard]] std::uint32_t cluster_of_triangle(std::uint32_t object, std::uint32_t primitive,
                                                  std::uint32_t local_triangle) const noexcept;
  /// Cell index of object i for the portal stage, or 0xffffffff (not inside exactly one cell).
  [[nodiscard]] std::uint32_t object_cell(std::uint32_t object) const noexcept;
  /// Milliseconds the build took (objects, clusters and structure).
  [[nodiscard]] double build_ms() const noexcept;
  /// Heap bytes of the traversed structure: the spatial index (IndexStats::bytes) plus the
  /// culler's own traversal layout of it, the graph hierarchy arrays, or the flat SoA bounds.
  [[nodiscard]] std::size_t structure_bytes() const noexcept;
  /// Heap bytes of everything the culler holds (objects, clusters, cells, structure).
  [[nodiscard]] std::size_t memory_bytes() const noexcept;
  /// Appends the traversed structure's nodes with depth <= max_depth to `out`, parents before
  /// children along each path (flat: none; graph: subtree AABBs). Allocates; not a per-frame call.
  void structure_nodes(std::uint32_t max_depth, std::vector<StructureNode>& out) const;

 private:
  struct Impl;
  explicit Culler(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace cullkit
