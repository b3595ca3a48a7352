#pragma once
// Internal state of Culler and CullContext (not installed).
#include <cullkit/culling/culler.hpp>
#include <cullkit/raster/occlusion_buffer.hpp>
#include <cullkit/scene/obb.hpp>
#include <cullkit/spatial/bvh.hpp>
#include <cullkit/spatial/detail/huge_page_allocator.hpp>
#include <cullkit/spatial/query_scratch.hpp>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <span>
#include <thread>
#include <utility>
#include <vector>

namespace cullkit::detail {

inline constexpr std::uint32_t no_index = 0xffffffffu;

/// Heap bytes one buffer holds: a vector's capacity, or what a type that owns buffers reports
/// (capacity_bytes(), or a spatial index's IndexStats::bytes).
template <class Buffer>
[[nodiscard]] std::size_t buffer_bytes(const Buffer& b) noexcept {
  if constexpr (requires { b.capacity_bytes(); }) {
    return b.capacity_bytes();
  } else if constexpr (requires { b.stats().bytes; }) {
    return b.stats().bytes;
  } else {
    return b.capacity() * sizeof(typename Buffer::value_type);
  }
}

/// Calls f on each of `buffers`.
template <class F, class... Buffers>
void apply_to_each(F& f, const Buffers&... buffers) {
  (f(buffers), ...);
}

/// Sum of buffer_bytes() over what `for_each(f)` lists.
template <class ForEach>
[[nodiscard]] std::size_t listed_bytes(ForEach&& for_each) noexcept {
  std::size_t bytes = 0;
  for_each([&](const auto& buffer) { bytes += buffer_bytes(buffer); });
  return bytes;
}

/// Objects (mesh instances) and clusters in flat arrays.
struct CullUnits {
  // objects
  std::vector<NodeId> node;                   // object -> scene node
  std::vector<std::int32_t> object_mesh;      // object -> mesh index
  std::vector<std::uint32_t> object_of_node;  // node -> object or no_index
  // The per-id arrays that set_world() and update() reach at random (one entry per mover) sit on
  // huge pages (fewer TLB misses); the matrices are cache-line aligned, so that each is one line.
  std::vector<Aabb, HugePageAllocator<Aabb>> aabb;             // world box as of the last update()
  std::vector<Aabb, HugePageAllocator<Aabb>> local_aabb;       // local box (mesh or ObjectDesc bounds)
  std::vector<glm::mat4, HugePageAllocator<glm::mat4>> world;  // local-to-world, as of the last set_world()
  std::vector<float> cx, cy, cz, ex, ey, ez;  // SoA of aabb (centre / half extent); kept current by
                                              // update() for the flat structure only (its traversal)
  std::vector<std::uint32_t> triangles;       // per object
  std::vector<std::uint32_t> cluster_begin;   // objects + 1 entries
  std::vector<std::uint32_t> cell;            // per object: cell or no_index
  std::vector<std::uint32_t> touch_begin;     // objects + 1: cells whose closed bounds the box touches
  std::vector<std::uint32_t> touch_cells;
  // clusters
  std::vector<ClusterInfo> clusters;
  std::vector<std::uint32_t> cluster_local;         // global cluster -> mesh-local cluster table entry
  std::vector<std::uint32_t> local_index_begin;     // local clusters + 1; into local_indices
  std::vector<std::uint32_t> local_indices;         // vertex indices into the primitive, 3 per triangle
  std::vector<float> kcx, kcy, kcz, kex, key, kez;  // SoA of cluster aabbs
  // triangle -> mesh-local cluster: per mesh, per primitive offsets into tri_cluster
  std::vector<std::uint32_t> mesh_prim_begin;  // meshes + 1, into prim_tri_begin
  std::vector<std::uint32_t> prim_tri_begin;   // per (mesh, primitive): offset into tri_cluster, or no_index
  std::vector<std::uint32_t> prim_triangles;   // per (mesh, primitive): triangle count
  std::vector<std::uint32_t> tri_cluster;      // mesh-local cluster id per triangle
  std::vector<std::uint32_t> mesh_cluster_first;  // meshes + 1: first local cluster of each mesh
  std::vector<std::uint32_t> local_primitive;     // primitive of each local cluster
  // Occluder adjacency (OcclusionBuffer's watertight coverage): opposite vertices of every edge,
  // 3 per triangle, for unclustered primitives and parallel to local_indices for clusters.
  std::vector<std::uint32_t>
      prim_opposite_begin;  // per (mesh, primitive) like prim_tri_begin; no_index = clustered
  std::vector<std::uint32_t> prim_opposite;
  std::vector<std::uint32_t> local_opposite;
  // Convex occluders (OcclusionBuffer::draw_convex) of unclustered closed convex primitives, or
  // of primitives made of separate convex parts (build_convex_parts): per (mesh, primitive) the
  // first occluder k or no_index, and the count of its occluders k, k + 1, ...; occluder k's
  // vertices and plane triples are [convex_*_begin[k], convex_*_begin[k + 1]).
  std::vector<std::uint32_t> prim_convex;
  std::vector<std::uint32_t> prim_convex_parts;
  std::vector<std::uint32_t> convex_vertex_begin;
  std::vector<std::uint32_t> convex_plane_begin;
  std::vector<glm::vec3> convex_vertices;
  std::vector<std::uint32_t> convex_planes;
  std::vector<std::uint32_t> convex_adjacent;  // per plane triple: planes of its occluder it meets
  // Per mesh: a convex occluder k (as above) for a polytope inside the largest solid primitive of
  // a clustered mesh (inner_polytope.hpp, else inner_box.hpp), or no_index.
  std::vector<std::uint32_t> mesh_inner_convex;
  // Per mesh-local cluster, built once per mesh and shared by its instances: the distinct vertices
  // its triangles use (world bounds of an instance transform only these) and the local-space
  // normal cone (transformed for instances whose matrix is a similarity).
  std::vector<std::uint32_t> local_vertex_begin;  // local clusters + 1; into local_vertices
  std::vector<std::uint32_t> local_vertices;
  struct LocalCone {
    glm::vec3 apex;
    glm::vec3 axis;
    float cutoff;
  };
  std::vector<LocalCone> local_cone;
  std::vector<Aabb> local_cluster_aabb;      // per local cluster: box of its vertices
  std::vector<Sphere> local_cluster_sphere;  // per local cluster: sphere about that box's centre
  std::vector<Obb> local_cluster_obb;        // per local cluster: oriented box of its vertices

  [[nodiscard]] AabbSoaView object_soa() const noexcept { return {cx, cy, cz, ex, ey, ez}; }
  [[nodiscard]] AabbSoaView cluster_soa() const noexcept { return {kcx, kcy, kcz, kex, key, kez}; }

  /// Calls f on every array, the object SoA included.
  template <class F>
  void for_each_buffer(F&& f) const {
    apply_to_each(f, node, object_mesh, prim_triangles);
    apply_to_each(f, object_of_node, aabb, local_aabb, world, triangles, cluster_begin, cell);
    apply_to_each(f, touch_begin, touch_cells, clusters, cluster_local, local_index_begin, local_indices);
    apply_to_each(f, kcx, kcy, kcz, kex, key, kez);
    apply_to_each(f, mesh_prim_begin, prim_tri_begin, tri_cluster, mesh_cluster_first, local_primitive);
    apply_to_each(f, prim_opposite_begin, prim_opposite, local_opposite);
    apply_to_each(f, prim_convex, prim_convex_parts, convex_vertex_begin, convex_plane_begin, convex_vertices,
                  convex_planes, convex_adjacent, mesh_inner_convex);
    apply_to_each(f, local_vertex_begin, local_vertices, local_cone, local_cluster_aabb, local_cluster_sphere,
                  local_cluster_obb);
    for_each_object_soa_buffer(f);
  }
  /// Calls f on the object SoA arrays (the flat structure's whole traversal data).
  template <class F>
  void for_each_object_soa_buffer(F&& f) const {
    apply_to_each(f, cx, cy, cz, ex, ey, ez);
  }
};

/// Throws std::invalid_argument, naming the node or mesh, when the scene cannot be culled as it
/// is: the graph needs update(), a node's mesh index has no Scene::meshes entry, a mesh node's
/// world matrix is not finite, a used primitive has non-finite positions, indices out of range
/// or an index count that is not a multiple of 3 (scene_checks.cpp; runs before meshoptimizer).
void check_scene(const Scene& scene);

/// The copy of the scene a Culler reads after build: the meshes' positions, indices and material
/// flags the occlusion stage draws occluders with (world matrices are CullUnits::world; normals,
/// names and the graph left out). Empty when occlusion is not configured: no other stage reads
/// the scene after build.
struct SceneSnapshot {
  Scene scene;
  /// Heap bytes of the copy.
  [[nodiscard]] std::size_t capacity_bytes() const noexcept;
};
/// Copies what cull() reads from `scene` into `out` (nothing unless `occlusion`).
void take_snapshot(const Scene& scene, bool occlusion, SceneSnapshot& out);

/// Builds objects and clusters from a scene (throws std::invalid_argument on bad input).
void build_units(const Scene& scene, const ClusterConfig& config, CullUnits& units);
/// True when the linear part is a rotation (mirrored or not) times a uniform scale (to a relative
/// tolerance of 1e-5): such a matrix maps a valid normal cone to a valid normal cone.
[[nodiscard]] bool is_similarity(const glm::mat3& a) noexcept;
/// World bounds of mesh-local cluster `lc` of an instance with matrix `w`: box and sphere
/// transformed from the cluster's local ones (conservative under any affine matrix); the cone
/// transformed exactly when `similar`, otherwise widened to a conservative bound under the
/// affine matrix (culling_units.cpp; the build then recomputes it from world triangles).
void place_cluster(const CullUnits& u, std::uint32_t lc, const glm::mat4& w, bool similar,
                   ClusterInfo& ci) noexcept;
/// Assigns objects to cells (an object belongs to a cell only when its box lies inside it).
void assign_cells(const Scene& scene, CullUnits& units);

/// The scene graph hierarchy in preorder: subtree of position p is [p, skip[p]).
struct GraphHierarchy {
  std::vector<std::uint32_t> skip;  // end of subtree
  std::vector<std::uint16_t> depth;
  std::vector<std::uint32_t> object;  // object at p or no_index
  std::vector<std::uint32_t>
      object_begin;  // objects of subtree p: preorder_objects[object_begin[p] .. object_begin[skip[p]])
  std::vector<std::uint32_t> preorder_objects;
  std::vector<Sphere> sub_sphere, own_sphere;
  std::vector<Aabb> sub_aabb, own_aabb;
  std::vector<Obb> sub_obb, own_obb;
  std::uint32_t max_depth{0};

  /// Calls f on every array.
  template <class F>
  void for_each_buffer(F&& f) const {
    apply_to_each(f, skip, depth, object, object_begin, preorder_objects);
    apply_to_each(f, sub_sphere, own_sphere, sub_aabb, own_aabb, sub_obb, own_obb);
  }
};
void build_graph_hierarchy(const Scene& scene, const CullUnits& units, GraphHierarchy& h);

/// One portal edge graph for the portal stage.
struct PortalGraph {
  std::vector<std::uint32_t> cell_portal_begin;  // cells + 1
  struct Link {
    std::uint32_t portal;
    std::uint32_t to;
  };
  std::vector<Link> links;                   // cell -> neighbour via portal
  std::vector<glm::vec3> polygon_points;     // all portal polygons
  std::vector<std::uint32_t> polygon_begin;  // portals + 1
  std::vector<Aabb> cell_bounds;
  std::vector<glm::vec4> portal_plane;  // plane of each portal (n, d), unit n

  /// Calls f on every array.
  template <class F>
  void for_each_buffer(F&& f) const {
    apply_to_each(f, cell_portal_begin, links, polygon_points, polygon_begin, cell_bounds, portal_plane);
  }
};
void build_portal_graph(const Scene& scene, PortalGraph& g);

/// Spatial structures (only the configured one is built; spatial_structures.hpp).
struct SpatialStructures;
/// Calls f on every buffer of the spatial structures (defined in spatial_structures.hpp).
template <class Structures, class F>
void for_each_spatial_buffer(Structures& s, F&& f);

/// The BVH re-laid for the single-view frustum fast path (frustum_bvh.cpp): nodes as built,
/// leaf-order ids and SoA boxes, subtree slot ranges, prefix sums of triangles in leaf order.
struct FlatBvh {
  /// SAH cost of testing one leaf box against a node visit's 1: leaves are classified eight boxes
  /// per SIMD batch, so a box costs a fraction of a node (its test, stack push and pop).
  static constexpr float box_cost = 0.125f;
  std::vector<BvhNode> nodes;
  std::vector<std::uint32_t> ids;
  std::vector<std::uint32_t> range_begin, range_end;  // per node: subtree leaf slots
  std::vector<float> cx, cy, cz, ex, ey, ez;          // leaf-order boxes (centre / half extent)
  std::vector<std::uint64_t> triangle_prefix;         // slots + 1
  std::vector<std::uint32_t> slot_of;                 // per object id: leaf slot or no_index
  std::vector<Aabb> slot_box;                         // per slot: its object's world box (min/max)
  std::vector<std::uint32_t> leaf_of_slot;            // per slot: its leaf's ordinal in leaf_nodes
  std::vector<std::uint64_t> leaf_dirty;              // bit per leaf ordinal: a slot moved since refit()
  std::vector<std::uint32_t> leaf_nodes;              // leaf node indices, ascending (refit's first pass)
  std::vector<std::uint32_t> inner_nodes;             // inner node indices, descending (second pass)
  std::vector<double> leaf_share;                     // per leaf ordinal: count x half area (SAH)
  double leaf_area{0.0};                              // sum of leaf_share, kept by refit()
  double weighted_area{-1.0};                         // SAH sum: weight x area over the nodes (< 0: not yet)
  std::uint32_t dead{0};  // emptied slots (objects removed or moved out): traversals skip them
  void build(const Bvh& bvh, std::span<const std::uint32_t> object_triangles, std::size_t ids_total);
  /// Marks object `id`'s slot as moved to world box `box`: the box goes to the slot's leaf-order
  /// copy (a store the update loop fetches ahead) and its leaf is flagged, so refit() reads
  /// boxes in slot order instead of gathering them by id.
  void mark_moved(std::uint32_t id, const Aabb& box) noexcept {
    const std::uint32_t s = slot_of[id];
    slot_box[s] = box;
    const std::uint32_t leaf = leaf_of_slot[s];
    leaf_dirty[leaf >> 6] |= std::uint64_t{1} << (leaf & 63u);
  }
  /// Empties the leaf slot of object `id` and forgets it (slot_of = no_index): a removed object.
  /// The slot's box can be seen by nothing (negative SoA extent, written here), and range
  /// emission skips it.
  void kill(std::uint32_t id) noexcept;
  /// True when object `id` has a live slot here.
  [[nodiscard]] bool holds(std::uint32_t id) const noexcept {
    return id < slot_of.size() && slot_of[id] != no_index;
  }
  /// Live slots.
  [[nodiscard]] std::size_t live() const noexcept { return ids.size() - dead; }
  /// Refit: rewrites the SoA boxes of the moved slots' leaves from their slot boxes and every
  /// node box bottom-up (unions of the objects' min/max boxes, as Bvh::build makes them);
  /// returns the SAH cost (traversal cost 1, box_cost per leaf box, relative to the root's
  /// area), as Bvh::sah_cost() computes it (in double).
  double refit() noexcept;
  /// Calls f on every array.
  template <class F>
  void for_each_buffer(F&& f) const {
    apply_to_each(f, nodes, ids, range_begin, range_end, cx, cy, cz, ex, ey, ez);
    apply_to_each(f, triangle_prefix, slot_of, slot_box, leaf_of_slot, leaf_dirty, leaf_nodes, inner_nodes,
                  leaf_share);
  }
};
/// What the fast path counted.
struct FlatBvhResult {
  std::uint64_t nodes_visited{0};
  std::uint64_t nodes_inside{0};
  std::uint64_t triangles_kept{0};
};
struct ViewScratch;
/// One view through FlatBvh: marks kept objects visible in `out` and appends them to the
/// survivors. `scratch` holds >= max_leaf_size Containment bytes; node_hints may be null.
/// `stamp`: record the visited nodes for the hierarchical occlusion pass (the static tree only).
FlatBvhResult frustum_flat_bvh(const FlatBvh& tree, const PlaneSet& planes, CoherencyHint* node_hints,
                               SimdLevel simd, ViewScratch& vs, CullReason* out, Containment* scratch,
                               bool stamp = true);

/// Changes recorded by the object API and what the configured structure needs to follow them
/// (culler_objects.cpp; see "Engine objects and the update model" in culler.hpp).
struct DynamicState {
  static constexpr std::uint8_t live = 0, removed = 1, free_id = 2;
  static constexpr std::uint32_t overflow = no_index - 1;  // tree_ref: tested directly, not in the tree
  std::vector<std::uint8_t> state;        // per id: live, removed (still referenced) or free_id
  std::vector<std::uint32_t> move_stamp;  // per id: update number that applies its last move (0 never)
  /// A set_world() waiting for update(): the object's new world box, computed by set_world() (it
  /// reads the local box to check the matrix anyway), so update() touches no per-id matrix.
  struct PendingMove {
    std::uint32_t id;
    std::uint32_t first;  // 1 for the id's first set_world() since the last update()
    Aabb box;
  };
  std::vector<PendingMove> moved;          // set_world() calls since the last update(), in order
  std::vector<std::uint32_t> added;        // ids added since the last update()
  std::vector<std::uint32_t> removed_ids;  // ids removed since the last update()
  std::vector<std::uint32_t> free_ids;     // reusable ids
  std::vector<std::uint32_t> quarantine;   // removed ids the built structure still refers to
  std::vector<std::uint32_t> held_ids;     // BVH: removed while a background build is in flight
                                           // (its snapshot may hold them), reusable after its swap
  std::vector<std::uint8_t> detached;      // per id: ignore the built structure's entry
  std::uint32_t detached_count{0};
  std::vector<std::uint32_t> side;      // ids tested one by one beside the structure
  std::vector<std::uint32_t> side_pos;  // per id: index in side, or no_index
  std::vector<std::uint32_t> tree_ref;  // per id: loose-tree handle; KD/BSP/graph: 0 = in the tree,
                                        // overflow, or no_index = not in it
  std::vector<OccluderMesh> occluder;   // per id (objects added with add_object())
  std::size_t max_occluder_vertices{0};
  std::size_t removed_in_tree{0};  // BVH/KD/BSP: removed ids still in the built structure
  std::size_t loose_overflow{0};   // loose trees: objects outside the root's loose box
  std::uint64_t layout{1};         // advanced whenever contexts must grow (ids, nodes)
  std::size_t context_ids{0};      // ids a context is sized for (>= the id count)
  std::uint32_t updates{0};        // update() calls that applied changes (move_stamp's clock)
  double bvh_built_sah{0.0};       // moving tree: FlatBvh::refit() cost right after its last build
  double bvh_sah{0.0};             // and after the last refit
  double static_built_sah{0.0};    // static tree: the same two costs
  double static_sah{0.0};
  bool static_changed{false};  // a static-tree slot was moved or emptied since its last refit
  bool bvh_built{false};       // BVH: rebuild_structure() ran (the trees exist, maybe empty)
  bool pending{false};
  bool clustered_any{false};
  /// Updates after its last move past which an object counts as settled: a full BVH rebuild puts
  /// it back into the static tree.
  static constexpr std::uint32_t settle_updates = 64;

  /// True when object o moved within the last settle_updates updates.
  [[nodiscard]] bool moved_recently(std::uint32_t o) const noexcept {
    return move_stamp[o] != 0 && updates - move_stamp[o] < settle_updates;
  }

  /// Calls f on every array.
  template <class F>
  void for_each_buffer(F&& f) const {
    apply_to_each(f, state, move_stamp, moved, added, removed_ids, free_ids, quarantine, held_ids);
    apply_to_each(f, detached, side, side_pos, tree_ref, occluder);
  }
};

/// A full BVH rebuild on a worker thread (CullerConfig::background_rebuild; culler_objects.cpp).
/// The worker reads only this object's snapshot and writes only `tree`, `built_sah` and `failed`,
/// then sets `done` (release); update() reads them only after it sees `done` (acquire) and joins.
/// Nothing else is shared: cull() never looks at it, so no lock is needed (the design a thread
/// sanitizer would check: one writer, one hand-over through the flag).
struct BackgroundBuild {
  std::vector<BoxPrimitive> prims;       // snapshot: every live object's world box
  std::vector<std::uint32_t> triangles;  // snapshot: triangles per id (the layout's prefix sums)
  std::size_t ids_total{0};              // ids at the snapshot
  std::uint32_t leaf{1};
  std::uint32_t snapshot_update{0};  // DynamicState::updates when the snapshot was taken
  FlatBvh tree;                      // the worker's result
  double built_sah{0.0};             // its SAH cost as built
  bool failed{false};                // the build threw (update() then rebuilds synchronously)
  std::atomic<bool> done{false};
  std::thread worker;
  BackgroundBuild() = default;
  BackgroundBuild(const BackgroundBuild&) = delete;
  BackgroundBuild& operator=(const BackgroundBuild&) = delete;
  ~BackgroundBuild() {
    if (worker.joinable()) worker.join();  // a Culler destroyed mid-build waits for its worker
  }
};

struct CullerImpl {
  SceneSnapshot snapshot;       // everything read from the scene after build
  const Scene* scene{nullptr};  // &snapshot.scene (never the caller's scene)
  std::uint64_t generation{0};  // unique per build (process-wide counter); contexts carry it
  std::shared_ptr<const SharedRevision::Counter> revision;  // the built graph's structure revision
  std::uint64_t built_revision{0};                          // its value at build
  CullerConfig config;
  CullUnits units;
  GraphHierarchy graph;
  PortalGraph portals;
  std::unique_ptr<SpatialStructures> spatial;
  DynamicState dyn;
  std::unique_ptr<BackgroundBuild> background;  // BVH: the rebuild in flight, if any
  std::size_t structure_nodes{0};
  std::uint64_t total_triangles{0};  // over all objects (frustum counters derive culled = total - kept)
  double build_ms{0.0};

  /// Calls f on every buffer the culler owns, each once: memory_bytes() is their sum. Graph
  /// arrays and spatial structures that the configured structure does not use are empty.
  template <class F>
  void for_each_buffer(F&& f) const {
    f(snapshot);
    units.for_each_buffer(f);
    graph.for_each_buffer(f);
    portals.for_each_buffer(f);
    dyn.for_each_buffer(f);
    if (spatial) for_each_spatial_buffer(std::as_const(*spatial), f);
  }
  /// Calls f on the buffers of the structure the frustum stage traverses (structure_bytes()).
  template <class F>
  void for_each_structure_buffer(F&& f) const {
    switch (config.structure) {
      case CullStructure::flat:
        units.for_each_object_soa_buffer(f);
        break;
      case CullStructure::graph:
        graph.for_each_buffer(f);
        break;
      default:
        if (spatial) for_each_spatial_buffer(std::as_const(*spatial), f);
        break;
    }
  }
};

/// Sets up the dynamic state for the objects a build made: every id live and in the structure
/// (culler_objects.cpp).
void init_dynamic_state(CullerImpl& c);
/// (Re)builds the configured spatial index over every live object with bounds and resets the
/// side list, detached marks and quarantine (culler_objects.cpp; not for flat or graph).
void rebuild_structure(CullerImpl& c);
/// Builds the spatial index of config.structure over the live objects (and the BVH fast-path
/// layout), recording each object's entry in dyn.tree_ref; returns its node count
/// (culler_build.cpp).
std::size_t build_spatial_structures(const CullerConfig& config, const CullUnits& units, DynamicState& dyn,
                                     SpatialStructures& out);
/// Builds a binned-SAH BVH over `prims` and lays it out as `out` (empty prims: an empty layout;
/// culler_build.cpp). Throws std::invalid_argument on bad bounds.
void build_flat_bvh(std::span<const BoxPrimitive> prims, std::uint32_t leaf,
                    std::span<const std::uint32_t> object_triangles, std::size_t ids_total, FlatBvh& out);

/// A narrowed frustum of the portal stage, linked per cell.
struct PortalFrustum {
  PlaneSet planes;
  std::uint32_t next;  // next frustum of the same cell or no_index
};

/// Per-view scratch.
struct ViewScratch {
  std::vector<std::uint32_t> survivors;        // visible objects after the frustum stage, then pruned
  std::vector<std::uint8_t> survivor_inside;   // object fully inside the view frustum
  std::vector<CoherencyHint> node_hints;       // per hierarchy node
  std::vector<CoherencyHint> object_hints;     // per object
  std::vector<CullReason> cluster_reason;      // per cluster
  std::vector<std::uint8_t> previous_visible;  // per object, last frame
  bool has_previous{false};
  // Occlusion rest (OcclusionConfig::futile_frames): consecutive futile frames, frames left to
  // rest, and the view direction and frustum survivor count of the last frame the stage ran.
  struct OcclusionRest {
    std::uint32_t futile{0};
    std::uint32_t rest_left{0};
    glm::vec3 forward{0.0f};
    std::size_t survivors{0};
  } occlusion_rest;
  // BVH fast path: per FlatBvh node, node_stamp == bvh_stamp when the node was visited and not
  // outside this frame, bvh_stamp + 1 when it was inside (its whole subtree survives). The
  // hierarchical occlusion pass walks exactly these nodes. bvh_stamp_valid: set by the fast path,
  // cleared by the occlusion stage.
  std::vector<std::uint32_t> node_stamp;
  std::uint32_t bvh_stamp{0};
  bool bvh_stamp_valid{false};
  // Loose octree / quadtree, KD-tree, BSP, single-view traversal: per tree node classified this frame,
  // tree_stamp == tree_stamp_value + 1 when it lay outside the frustum, tree_stamp_value when it
  // did not (nodes below an inside node are not classified). The hierarchical occlusion pass
  // walks the tree front to back and prunes the outside ones. tree_stamp_valid as bvh_stamp_valid.
  std::vector<std::uint32_t> tree_stamp;
  std::uint32_t tree_stamp_value{0};
  bool tree_stamp_valid{false};

  /// Calls f on every buffer.
  template <class F>
  void for_each_buffer(F&& f) const {
    apply_to_each(f, survivors, survivor_inside, node_hints, object_hints, cluster_reason, previous_visible);
    apply_to_each(f, node_stamp, tree_stamp);
  }
};

struct ContextImpl {
  std::uint64_t generation{0};  // of the Culler build that made it (0 = none)
  std::uint64_t layout{0};      // DynamicState::layout it was sized for
  ViewScratch views[Culler::max_views];
  std::vector<Containment> containment;  // flat path scratch (objects or clusters)
  std::vector<std::uint32_t> ids;        // scratch ids
  // portal stage
  std::vector<PortalFrustum> portal_frusta;
  std::vector<std::uint32_t> cell_head;  // first frustum per cell
  std::vector<std::uint8_t> on_path;     // per cell
  struct PortalItem {
    std::uint32_t cell;
    std::uint32_t frustum;
    std::uint32_t depth;
    std::uint32_t link_cursor;
  };
  std::vector<PortalItem> portal_stack;
  std::vector<glm::vec3> poly_a, poly_b;
  // occlusion stage
  OcclusionBuffer occlusion;                  // conservative occluder depth, tiled
  mutable std::vector<float> depth_readback;  // row-major copy made by occlusion_depth()
  bool occlusion_ran{false};                  // the last frame ran the occlusion stage
  struct Occludee {
    float key;                     // nearest view depth (candidates: -projected area)
    std::uint32_t unit;            // object index, or cluster index | 0x80000000
    std::uint16_t x0, y0, x1, y1;  // covering pixel rectangle (inclusive)
    float area;                    // projected area, fraction of the screen
  };
  std::vector<Occludee> occludees;
  std::vector<Occludee> occludee_sort_buffer;   // bucket pass of the front-to-back sort
  std::vector<std::uint32_t> occludee_buckets;  // bucket starts of that pass
  std::vector<Occludee> candidates;             // occluder candidates, key = -projected area
  std::vector<std::uint32_t> occluders;         // units drawn this frame
  std::vector<std::uint8_t> drawn;              // per object: drawn as occluder this frame
  std::vector<std::uint8_t> cluster_drawn;      // per cluster: drawn as occluder this frame
  std::vector<std::uint8_t>
      unit_state;  // hierarchical pass, per object: 0 not a survivor, 1 survivor, 2 kept
  std::vector<std::uint32_t> occluder_objects;   // objects drawn whole this frame (accessor)
  std::vector<std::uint32_t> occluder_clusters;  // clusters drawn this frame (accessor)
  std::vector<std::uint32_t> level_mask;         // graph traversal: child mask per depth
  QueryScratch query_scratch;                    // spatial-index mailbox

  /// Calls f on every buffer the context owns, each once: capacity_bytes() is their sum. A buffer
  /// added to the context must be listed here.
  template <class F>
  void for_each_buffer(F&& f) const {
    for (const ViewScratch& v : views) v.for_each_buffer(f);
    apply_to_each(f, containment, ids, level_mask, query_scratch);
    apply_to_each(f, portal_frusta, cell_head, on_path, portal_stack, poly_a, poly_b);
    // occlusion stage
    apply_to_each(f, occlusion, depth_readback, occludees, occludee_sort_buffer, occludee_buckets,
                  candidates);
    apply_to_each(f, occluders, drawn, cluster_drawn, unit_state, occluder_objects, occluder_clusters);
  }
};

/// Everything a stage after the frustum stage needs for one view.
struct StageFrame {
  const View* view;
  PlaneSet frustum;  // view frustum planes
  bool perspective;  // false for orthographic matrices
  ViewScratch* scratch;
  CullReason* objects;  // caller's output
  CullStats* stats;
};

/// Removes survivors for which keep(i) is false (order kept); returns removed count.
template <class Keep>
std::size_t compact_survivors(ViewScratch& vs, Keep keep) {
  std::size_t w = 0;
  const std::size_t n = vs.survivors.size();
  for (std::size_t r = 0; r < n; ++r) {
    if (keep(vs.survivors[r], vs.survivor_inside[r] != 0)) {
      vs.survivors[w] = vs.survivors[r];
      vs.survivor_inside[w] = vs.survivor_inside[r];
      ++w;
    }
  }
  vs.survivors.resize(w);
  vs.survivor_inside.resize(w);
  return n - w;
}

/// Sizes every buffer of a context afresh for the culler's current ids, clusters and structure
/// nodes (culler_build.cpp): make_context(), and a cull() after adds or a rebuild.
void size_context(const CullerImpl& c, ContextImpl& ctx);

/// Frustum stage (frustum_stage.cpp) for every view of one cull_views() call: one traversal of
/// the configured structure shared by all views, then per view the cluster tests of the survivors
/// that straddle the frustum and the frustum counters. Expects each frame's outputs filled with
/// CullReason::frustum and its survivor lists empty.
void run_frustum_stage(const CullerImpl& c, ContextImpl& ctx, std::span<StageFrame> frames);
/// Portal stage (portal_stage.cpp).
void run_portal_stage(const CullerImpl& c, ContextImpl& ctx, StageFrame& f);
/// Cluster backface stage (backface_stage.cpp).
void run_backface_stage(const CullerImpl& c, ContextImpl& ctx, StageFrame& f);
/// Occlusion stage (occlusion_stage.cpp).
void run_occlusion_stage(const CullerImpl& c, ContextImpl& ctx, StageFrame& f);
// Culls the clusters of solid primitives wholly beyond the near plane whose normal cone faces
// away: hidden by their own front faces (occlusion_self.cpp). Compacts the survivors.
void cull_self_occluded(const CullerImpl& c, StageFrame& f);
/// Culls object o at object level for `reason`: marks its clusters too.
inline void cull_object(const CullerImpl& c, StageFrame& f, std::uint32_t o, CullReason reason) {
  f.objects[o] = reason;
  const std::uint32_t k0 = c.units.cluster_begin[o], k1 = c.units.cluster_begin[o + 1];
  for (std::uint32_t k = k0; k < k1; ++k) {
    if (f.scratch->cluster_reason[k] == CullReason::visible) f.scratch->cluster_reason[k] = reason;
  }
}

using Clock = std::chrono::steady_clock;
inline double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace cullkit::detail

namespace cullkit {
// The public classes' pimpls are the internal state itself.
struct Culler::Impl : detail::CullerImpl {};
struct CullContext::Impl : detail::ContextImpl {};
}  // namespace cullkit
