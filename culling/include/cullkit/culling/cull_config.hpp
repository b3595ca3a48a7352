#pragma once
// Configuration of a Culler: which stages run, which structure is traversed, how meshes are
// split into clusters, and the occlusion-culling parameters.
#include <cullkit/culling/frustum_batch.hpp>

#include <cstdint>
#include <vector>

namespace cullkit {

/// Culling stages as bit flags (combine with |).
enum class CullStage : std::uint8_t {
  none = 0,       ///< No stage: everything is kept.
  frustum = 1,    ///< Hierarchical view-frustum culling.
  backface = 2,   ///< Cluster normal-cone backface culling (backface_safe primitives only).
  portal = 4,     ///< Cell-and-portal visibility (scenes with cells).
  occlusion = 8,  ///< Hi-Z occlusion culling against inner-conservative occluder depth.
  all = 15,       ///< Every stage.
};
/// Union of stage flags.
[[nodiscard]] constexpr CullStage operator|(CullStage a, CullStage b) noexcept {
  return static_cast<CullStage>(static_cast<std::uint8_t>(a) | static_cast<std::uint8_t>(b));
}
/// True when `set` contains stage `s`.
[[nodiscard]] constexpr bool has_stage(CullStage set, CullStage s) noexcept {
  return (static_cast<std::uint8_t>(set) & static_cast<std::uint8_t>(s)) != 0;
}

/// Why an object or cluster is not drawn (one byte per unit in the caller's output buffer).
enum class CullReason : std::uint8_t {
  visible = 0,    ///< Kept by every stage that ran.
  frustum = 1,    ///< Outside the view frustum.
  portal = 2,     ///< Not seen through any chain of portals.
  backface = 3,   ///< Cluster: every triangle faces away from the eye.
  occlusion = 4,  ///< Hidden behind occluders (conservatively, unless fragment_threshold > 0).
};

/// The hierarchy (or flat array) the frustum stage traverses.
enum class CullStructure : std::uint8_t {
  flat,      ///< Flat SoA array of object AABBs, SIMD batch kernel (no hierarchy).
  graph,     ///< The scene graph's own subtree bounds (volume chosen by GraphVolume).
  octree,    ///< Loose octree (spatial module).
  quadtree,  ///< Loose quadtree over the ground plane (spatial module).
  kdtree,    ///< SAH KD-tree (spatial module).
  bsp,       ///< Object BSP (spatial module).
  bvh,       ///< Binned-SAH BVH (spatial module).
};

/// Bounding volume used when traversing the scene graph hierarchy.
enum class GraphVolume : std::uint8_t {
  sphere,  ///< Subtree bounding spheres (cheapest test, loosest).
  aabb,    ///< Subtree AABBs (n/p-vertex test).
  obb,     ///< Subtree OBBs (tightest, dearest).
};

/// Whether one mesh is split into clusters (ClusterConfig::per_mesh).
enum class MeshClustering : std::uint8_t {
  automatic,  ///< Clustered when a primitive has at least ClusterConfig::min_triangles triangles.
  never,      ///< One unit per instance, whatever its size.
  always,     ///< Clustered whenever it has triangles.
};

/// How large meshes are split into clusters (meshoptimizer meshlets). Meshlets and their
/// local-space bounds are built once per mesh and shared by every instance of it.
struct ClusterConfig {
  bool enabled{true};                ///< Split large primitives into clusters.
  std::uint32_t min_triangles{256};  ///< A mesh with a primitive this large is clustered (all its primitives,
                                     ///< so every triangle of a clustered object is in a cluster).
  std::uint32_t max_triangles{124};  ///< Triangles per cluster (64..128 recommended, <= 512).
  std::uint32_t max_vertices{64};    ///< Vertices per cluster (<= 255).
  float cone_weight{0.25f};          ///< meshopt cone weight: 0 = compact, 1 = narrow cones.
  /// Per-mesh choice, indexed like Scene::meshes: empty = automatic for every mesh, otherwise
  /// exactly one entry per mesh (Culler::build throws std::invalid_argument on another size).
  /// Ignored when `enabled` is false.
  std::vector<MeshClustering> per_mesh;
};

/// Occlusion-culling parameters.
struct OcclusionConfig {
  int width{768};                   ///< Occlusion buffer width, pixels (256..1024 typical).
  int height{384};                  ///< Occlusion buffer height, pixels (128..512 typical).
  std::uint32_t max_occluders{64};  ///< Occluders drawn before occludees are tested.
  float min_occluder_area{0.0f};    ///< Minimum projected area (fraction of screen) to occlude.
  /// Minimum projected rectangle area per triangle, in occlusion-buffer pixels, for a unit to be
  /// drawn as an occluder: whole-pixel coverage gains nothing from triangles much smaller than a
  /// pixel, and drawing them costs the same (units reaching in front of the near plane are drawn
  /// whatever their size).
  float min_occluder_pixels_per_triangle{1.0f};
  std::uint32_t max_occluder_triangles{65536};  ///< Triangle budget per frame for occluder drawing.
  /// Occluders must pay for themselves: past the first occluder_free_triangles of a frame, more
  /// are drawn only while the stage has proven at least one unit hidden per
  /// occluder_triangles_per_hidden triangles drawn beyond them (0 = no such limit); a draw also
  /// counts one triangle per 8 tiles it rasterised. The unit about to be drawn counts, and in the
  /// hierarchical walk units reaching in front of the near plane obey the rule too, so a frame
  /// that hides nothing draws at most this many triangles (the per-unit path draws its first
  /// max_occluders candidates regardless). Keeps the stage cheap where drawing hides nothing.
  /// Smaller on the futile frames of a still view before it rests (futile_halvings), and on
  /// frames with few units to test (occluder_free_triangles_per_unit).
  std::uint32_t occluder_free_triangles{4096};
  std::uint32_t occluder_triangles_per_hidden{256};  ///< See occluder_free_triangles.
  /// The free allowance is at most this many triangles per unit (object or cluster) the stage
  /// tests in the frame: where only a few units could be hidden, thousands of occluder triangles
  /// cannot pay for themselves (0 = no such cap). Occluders drawn while units are being proven
  /// hidden still earn occluder_triangles_per_hidden each.
  std::uint32_t occluder_free_triangles_per_unit{64};
  std::uint32_t batch_size{64};         ///< Occludees tested per batch before the found-visible
                                        ///< ones are drawn as occluders (front-to-back).
  bool visible_become_occluders{true};  ///< Draw visible units as occluders for what lies behind.
  bool use_previous_visible{false};     ///< Also draw last frame's visible set (kept in context).
  /// Hierarchical occludee tests (BVH, octree, quadtree, KD-tree and BSP, single-view cull()):
  /// the tree's nodes in the frustum walked front to back, each node box tested before its
  /// subtree, visible units drawn as occluders as they are met. Off (and for flat and graph):
  /// every survivor tested on its own, largest occluders first.
  bool hierarchical{true};
  /// Union coverage for dense meshes (OcclusionBuffer, OccluderCoverage): an object whose
  /// triangles average under union_pixels_per_triangle pixels of its projected box, wholly beyond
  /// the near plane, is drawn whole (all its clusters at once) by the coverage of its triangles'
  /// union, so meshes of sub-pixel triangles occlude. Only objects whose union draw (charged a
  /// quarter of their triangles) fits occluder_free_triangles and max_occluder_triangles: larger
  /// ones (a level exported as one mesh) are drawn cluster by cluster. Conservative; off =
  /// per-triangle rules only.
  bool union_coverage{true};
  float union_pixels_per_triangle{16.0f};  ///< See union_coverage.
  /// An object that union coverage draws whole is drawn only whole: when its union does not pay
  /// (occluder_free_triangles) or does not fit max_occluder_triangles, its clusters are not drawn
  /// one by one either. Per-triangle draws of its sub-pixel triangles cost about three times as
  /// much per triangle as the union draw and cover less of it, yet the pay rule admitted them one
  /// small cluster after another where it refused the whole. Off: such clusters are drawn on
  /// their own when the whole does not pay.
  bool union_whole_only{true};
  /// Self-occlusion: a cluster of a closed, consistently oriented primitive (Primitive::solid,
  /// either sidedness) whose object lies wholly beyond the near plane, and whose normal cone
  /// proves every triangle back-facing, is culled as hidden by its own primitive's front faces
  /// (conservative; docs/culling.md). Needs no buffer, so it also runs while the stage rests.
  bool self_occlusion{true};
  /// Inner polytopes: a clustered object whose mesh has a convex polytope inside its largest solid
  /// primitive (inner_polytope(), else inner_box(), found at build) draws it as a convex occluder,
  /// outside the pay rule, when the object's box lies wholly beyond the near plane (the eye is then
  /// outside the mesh). A few planes instead of a union draw of thousands of triangles
  /// (conservative; docs/culling.md).
  bool inner_boxes{true};
  /// Footprint tests: an object or cluster that its projected rectangle does not prove hidden is
  /// tested again on the exact projection of its oriented box (OcclusionBuffer::
  /// parallelepiped_visible): a rotated object's local box under its world matrix, a cluster's oriented
  /// box fitted to its vertices at build. A slab seen at an angle covers a fraction of its
  /// rectangle. Conservative (boxes padded for rounding; docs/culling.md); perspective views only.
  bool footprint_tests{true};
  /// Triangle tests: a cluster that its rectangle and footprint do not prove hidden is tested on
  /// its own triangles, each on the pixels its projection touches, row by row at the nearest depth
  /// of its part in the row (OcclusionBuffer::triangles_visible; conservative, docs/culling.md).
  bool triangle_tests{true};
  /// Second look: once the walk (or the per-unit batches) is done, every cluster it kept is tested
  /// again, on its rectangle, against the finished buffer. The walk tests an object's clusters
  /// before the occluders of the objects it meets later are drawn, so some clusters hidden by
  /// those were kept. Conservative; one rectangle test per kept cluster.
  bool retest_kept_clusters{true};
  /// Temporal rest, per view slot of a context (conservative: a resting stage culls nothing).
  /// After futile_frames consecutive frames in which the stage culled at most futile_fraction of
  /// the units (objects and clusters) it tested, it rests for up to rest_frames frames, keeping
  /// every survivor at no cost; it probes (runs) again at once when the view direction turns by
  /// more than reprobe_degrees or the frustum survivors change by more than a quarter, and rests
  /// again after a probe that is futile too. 0 = never rests (every frame runs the stage).
  /// Backoff: each futile probe after the first rest doubles both the rest and the turn that
  /// ends it, up to 2^max_rest_doublings times (15 frames and 5 degrees, then 30 and 10, ... 240
  /// and 80); a probe that culls more than futile_fraction starts over from rest_frames.
  std::uint32_t futile_frames{4};
  float futile_fraction{0.01f};                     ///< See futile_frames.
  std::uint32_t rest_frames{15};                    ///< See futile_frames.
  float reprobe_degrees{5.0f};                      ///< See futile_frames.
  std::uint32_t max_rest_doublings{4};              ///< See futile_frames (at most 16).
  std::vector<std::uint32_t> designated_occluders;  ///< Object indices always drawn as occluders.
  /// The pay rule across frames: while a still view gathers the futile frames that start a rest
  /// (frames 2 to futile_frames of a futile run, turned by at most reprobe_degrees since the last
  /// one and with frustum survivors within a quarter of its), each frame gets
  /// occluder_free_triangles halved futile_halvings times per futile frame before it (4096, then
  /// 1024, 256, 64 by default): drawing there just hid next to nothing. Probes after a rest and
  /// turned views get the whole allowance, since they test whether the view has changed.
  /// Conservative (it only draws less). 0 = off; ignored when futile_frames is 0.
  std::uint32_t futile_halvings{2};
  /// NON-CONSERVATIVE when > 0: cull a unit when fewer than n of its occlusion-buffer pixels
  /// would be visible (a screen-size LOD threshold). Default 0 = conservative.
  std::uint32_t fragment_threshold{0};
};

/// Portal-traversal limits (bounded cycles, fixed scratch).
struct PortalConfig {
  int max_depth{32};    ///< Longest portal chain followed.
  int max_frusta{512};  ///< Narrowed frusta per frame; past it the stage keeps all.
};

/// Everything a Culler is built with.
struct CullerConfig {
  CullStage stages{CullStage::frustum};         ///< Stages run by cull().
  CullStructure structure{CullStructure::bvh};  ///< Traversed structure for the frustum stage.
  GraphVolume graph_volume{GraphVolume::aabb};  ///< Volume for CullStructure::graph.
  ClusterConfig clusters;                       ///< Mesh splitting.
  OcclusionConfig occlusion;                    ///< Occlusion stage.
  PortalConfig portals;                         ///< Portal stage.
  SimdLevel simd{SimdLevel::best};              ///< Kernels of the frustum batches and occlusion buffer.
  bool plane_coherency{true};                   ///< Test last frame's rejecting plane first.
  std::uint32_t leaf_size{8};                   ///< Objects per leaf for the spatial structures.
  /// BVH: full rebuilds run on a worker thread owned by the Culler over a snapshot of the boxes,
  /// the old trees refit and culled until update() swaps the new one in (see the update model).
  bool background_rebuild{false};
};

}  // namespace cullkit
