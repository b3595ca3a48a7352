// Occlusion stage: occluders drawn depth-only and conservatively into the context's
// OcclusionBuffer (raster/occlusion_buffer.hpp: whole-pixel coverage, watertight across shared
// edges, near-crossing triangles drawn beyond the near plane), and occludees (objects, or the
// clusters of clustered objects) tested front to back with the screen rectangle of their box and
// its nearest depth. Units found visible are drawn as occluders for what lies behind them. Two
// paths: hierarchical (the BVH nodes the frustum fast path stamped, walked nearer child first,
// each node box tested before its subtree; units drawn as they are met) and per unit (every
// survivor projected, the largest drawn first, then batches front to back).
//
// Conservativeness: the buffer only ever holds depths behind which drawn geometry covers the
// whole pixel; an occludee is culled only when its nearest possible depth lies behind every
// pixel of a rectangle covering its whole projection (project_box: the pixels its corners'
// exact projection touches), with a relative depth margin of 1e-5. Boxes reaching in front of the near plane
// are never culled, but they are occluders like any other. fragment_threshold > 0 is the opt-in exception.
//
// Orthographic views: the buffer measures depth as w' = 1 / (4 - t) (OcclusionProjection), so
// occluders and occludees are compared on the same strictly increasing depth.
#include "culler_impl.hpp"
#include "spatial_structures.hpp"

#include <cullkit/culling/depth_sort.hpp>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <optional>
#include <type_traits>

namespace cullkit::detail {
namespace {

constexpr std::uint32_t cluster_flag = 0x80000000u;
// Candidate key of an object reaching in front of the near plane: ahead of every on-screen area
// (keys are -area >= -1), since such an object is right at the camera.
constexpr float near_candidate_key = -2.0f;

// An occludee (or occluder candidate) carrying its rectangle, so boxes are projected once.
ContextImpl::Occludee occludee(float key, std::uint32_t unit, const ProjectedBox& r) noexcept {
  return {key,
          unit,
          static_cast<std::uint16_t>(r.rect.x0),
          static_cast<std::uint16_t>(r.rect.y0),
          static_cast<std::uint16_t>(r.rect.x1),
          static_cast<std::uint16_t>(r.rect.y1),
          r.area};
}

struct OcclusionFrame {
  const CullerImpl& c;
  ContextImpl& ctx;
  StageFrame& f;
  std::uint64_t budget;     // triangles left under max_occluder_triangles
  std::uint64_t allowance;  // this frame's free allowance (occluder_free_triangles, or less)
  std::uint64_t drawn{0};   // occluder work this frame, in triangles (see charge())
  std::uint64_t hidden{0};  // units proven hidden so far (objects, clusters, nodes' objects)
  PlaneSet near_only{};     // the view's near plane alone (objects wholly beyond it)

  // Counts a draw's work against the free allowance: its triangles, plus one per
  // tiles_per_triangle 8 x 8 tiles it rasterised, so that screen-filling triangles pay for their
  // fill as well as their setup (setting up one triangle costs about as much as that many tiles).
  static constexpr std::uint64_t tiles_per_triangle = 8;
  // A union-coverage draw is charged one triangle per this many: it sets up no triangle, and
  // costs per triangle a few crossings and compares (measured: 1/5 to 1/7 of the per-triangle
  // rules on a sphere of 20k sub-pixel triangles; charged a quarter to stay on the safe side).
  static constexpr std::uint64_t union_triangles_per_triangle = 4;
  [[nodiscard]] static std::uint64_t union_charge(std::uint64_t triangles) noexcept {
    return (triangles + union_triangles_per_triangle - 1) / union_triangles_per_triangle;
  }
  void charge(std::uint64_t triangles, std::uint64_t tiles_before) noexcept {
    drawn += triangles + (ctx.occlusion.stats().tiles_touched - tiles_before) / tiles_per_triangle;
  }

  // Whether drawing `triangles` more occluder triangles still pays (see
  // OcclusionConfig::occluder_free_triangles): the unit about to be drawn counts too, so one
  // large mesh cannot overrun the free allowance on a frame that has hidden nothing yet.
  [[nodiscard]] bool paying(std::uint64_t triangles) const noexcept {
    const OcclusionConfig& cfg = c.config.occlusion;
    const std::uint64_t after = drawn + triangles;
    if (cfg.occluder_triangles_per_hidden == 0 || after <= allowance) return true;
    return after - allowance <= hidden * cfg.occluder_triangles_per_hidden;
  }
};

// Draws primitive `prim` (a (mesh, primitive) index) as its convex occluders, when it has them:
// false when it has none or one declined (it reaches in front of the near plane), so that its
// triangles are drawn instead (parts drawn already stay: each is conservative on its own).
bool draw_convex_parts(OcclusionFrame& of, const glm::mat4& m, std::uint32_t prim) {
  const CullUnits& u = of.c.units;
  const std::uint32_t k0 = u.prim_convex[prim];
  if (k0 == no_index) return false;
  for (std::uint32_t k = k0; k < k0 + u.prim_convex_parts[prim]; ++k) {
    const std::uint32_t v0 = u.convex_vertex_begin[k], v1 = u.convex_vertex_begin[k + 1];
    const std::uint32_t q0 = u.convex_plane_begin[k], q1 = u.convex_plane_begin[k + 1];
    const std::uint64_t tiles = of.ctx.occlusion.stats().tiles_touched;
    if (of.ctx.occlusion.draw_convex(m, std::span<const glm::vec3>(u.convex_vertices.data() + v0, v1 - v0),
                                     std::span<const std::uint32_t>(u.convex_planes.data() + q0, q1 - q0),
                                     std::span<const std::uint32_t>(u.convex_adjacent.data() + q0 / 3,
                                                                    (q1 - q0) / 3)) != RasterStatus::ok) {
      return false;
    }
    of.charge((q1 - q0) / 3, tiles);  // one plane costs about what one triangle's setup does
  }
  return true;
}

void draw_object(OcclusionFrame& of, std::uint32_t o) {
  const Scene& scene = *of.c.scene;
  const CullUnits& u = of.c.units;
  if (of.c.dyn.state[o] != DynamicState::live) return;  // a removed designated occluder
  const std::int32_t mi = u.object_mesh[o];
  const glm::mat4 m = of.f.view->view_projection * u.world[o];
  if (mi < 0) {
    // An object added through the engine API: its occluder triangles are the engine's spans.
    const OccluderMesh& om = of.c.dyn.occluder[o];
    const auto tris = static_cast<std::uint32_t>(om.indices.size() / 3);
    if (tris == 0 || tris > of.budget) return;
    of.budget -= tris;
    const std::uint64_t tiles = of.ctx.occlusion.stats().tiles_touched;
    (void)of.ctx.occlusion.draw(m, om.positions, om.indices, {});
    of.charge(tris, tiles);
    of.f.stats->occluder_triangles += tris;
    ++of.f.stats->occluders_drawn;
    of.ctx.occluder_objects.push_back(o);
    return;
  }
  const Mesh& mesh = scene.meshes[static_cast<std::size_t>(mi)];
  const std::uint32_t prim0 = u.mesh_prim_begin[static_cast<std::size_t>(mi)];
  for (std::size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
    const Primitive& p = mesh.primitives[pi];
    if (p.triangle_count() > of.budget) return;
    of.budget -= p.triangle_count();
    if (draw_convex_parts(of, m, prim0 + static_cast<std::uint32_t>(pi))) {
      of.f.stats->occluder_triangles += p.triangle_count();
      continue;
    }
    const std::uint32_t at = u.prim_opposite_begin[prim0 + pi];
    const std::span<const std::uint32_t> opposite =
        at == no_index ? std::span<const std::uint32_t>()
                       : std::span<const std::uint32_t>(u.prim_opposite.data() + at, p.indices.size());
    const std::uint64_t tiles = of.ctx.occlusion.stats().tiles_touched;
    (void)of.ctx.occlusion.draw(m, p.positions, p.indices, opposite,
                                of.c.config.occlusion.union_coverage ? OccluderCoverage::automatic
                                                                     : OccluderCoverage::triangles_only);
    of.charge(p.triangle_count(), tiles);
    of.f.stats->occluder_triangles += p.triangle_count();
  }
  ++of.f.stats->occluders_drawn;
  of.ctx.occluder_objects.push_back(o);  // reserved for every object: never reallocates
}

// The convex occluder inside object o's mesh (CullUnits::mesh_inner_convex), or no_index.
std::uint32_t inner_box_of(const CullUnits& u, std::uint32_t o) noexcept {
  const std::int32_t mi = u.object_mesh[o];
  return mi < 0 ? no_index : u.mesh_inner_convex[static_cast<std::size_t>(mi)];
}

// Draws clustered object o's inner polytope (CullUnits::mesh_inner_convex) as a convex occluder
// when its projected box `r` lies wholly beyond the near plane: the eye is then outside the mesh's
// bounding box, where a point of winding number zero sees nothing behind the polytope
// (inner_polytope.hpp). Charged its planes, like any convex occluder, but drawn whatever the pay
// rule says: it costs about what the object's own test does, and under the rule the first union
// draws of dense meshes spent the free allowance, so later objects' polytopes were not drawn
// (MetalRoughSpheresNoTextures: 0.80 against 0.84 of its hidden clusters culled). Not counted as a
// drawn object (its clusters are still drawn, or not, on their own merits).
void draw_inner_box(OcclusionFrame& of, std::uint32_t o, const ProjectedBox& r) {
  const CullUnits& u = of.c.units;
  const std::uint32_t k = inner_box_of(u, o);
  if (k == no_index || r.crosses_near || r.offscreen || !of.c.config.occlusion.inner_boxes) return;
  const std::uint32_t v0 = u.convex_vertex_begin[k], v1 = u.convex_vertex_begin[k + 1];
  const std::uint32_t q0 = u.convex_plane_begin[k], q1 = u.convex_plane_begin[k + 1];
  const std::uint64_t tiles = of.ctx.occlusion.stats().tiles_touched;
  if (of.ctx.occlusion.draw_convex(of.f.view->view_projection * u.world[o],
                                   std::span<const glm::vec3>(u.convex_vertices.data() + v0, v1 - v0),
                                   std::span<const std::uint32_t>(u.convex_planes.data() + q0, q1 - q0),
                                   std::span<const std::uint32_t>(u.convex_adjacent.data() + q0 / 3,
                                                                  (q1 - q0) / 3)) == RasterStatus::ok) {
    of.charge((q1 - q0) / 3, tiles);
    of.f.stats->occluder_triangles += 2 * (v1 - v0) - 4;  // a convex polytope's, triangulated (Euler)
    ++of.f.stats->occluders_drawn;
  }
}

void draw_cluster(OcclusionFrame& of, std::uint32_t k) {
  const CullUnits& u = of.c.units;
  const ClusterInfo& ci = u.clusters[k];
  if (ci.triangle_count > of.budget) return;
  of.budget -= ci.triangle_count;
  const Scene& scene = *of.c.scene;
  const Mesh& mesh = scene.meshes[static_cast<std::size_t>(u.object_mesh[ci.object])];
  const Primitive& p = mesh.primitives[ci.primitive];
  const std::uint32_t lc = u.cluster_local[k];
  const std::uint32_t i0 = u.local_index_begin[lc], i1 = u.local_index_begin[lc + 1];
  const glm::mat4 m = of.f.view->view_projection * u.world[ci.object];
  const std::uint64_t tiles = of.ctx.occlusion.stats().tiles_touched;
  // Per triangle only: the adjacency spans the primitive's other clusters, which this draw does
  // not hold, so union coverage (which needs every neighbour drawn) would not be conservative.
  (void)of.ctx.occlusion.draw(m, p.positions,
                              std::span<const std::uint32_t>(u.local_indices.data() + i0, i1 - i0),
                              std::span<const std::uint32_t>(u.local_opposite.data() + i0, i1 - i0),
                              OccluderCoverage::triangles_only);
  of.charge(ci.triangle_count, tiles);
  of.f.stats->occluder_triangles += ci.triangle_count;
  ++of.f.stats->occluders_drawn;
  of.ctx.occluder_clusters.push_back(k);  // reserved for every cluster
}

// Whether clustered object o is drawn whole by union coverage (OcclusionConfig::union_coverage):
// its union draw fits a frame's free allowance and max_occluder_triangles, its box lies wholly
// beyond the near plane, covers at least a tile of pixels, and its triangles average under
// union_pixels_per_triangle pixels of that box. A larger mesh (a level exported as one mesh, seen
// from outside) is drawn cluster by cluster: one union draw of it cost more than a frame's whole
// allowance and, its layers overlapping, hid less than its clusters do (zdm2 from outside: 288
// hidden clusters at 7.2 ms per view against 688 at 5.4 ms).
bool union_occluder(const OcclusionFrame& of, std::uint32_t o) noexcept {
  const OcclusionConfig& cfg = of.c.config.occlusion;
  if (!cfg.union_coverage) return false;
  const std::uint32_t triangles = of.c.units.triangles[o];
  if (triangles > cfg.max_occluder_triangles ||
      (cfg.occluder_triangles_per_hidden != 0 &&
       OcclusionFrame::union_charge(triangles) > cfg.occluder_free_triangles))
    return false;
  const OcclusionBuffer& ob = of.ctx.occlusion;
  const ProjectedBox r = project_box(of.f.view->view_projection, of.c.units.aabb[o], ob.near_depth(),
                                     ob.width(), ob.height(), ob.projection());
  if (r.crosses_near || r.offscreen) return false;
  const float pixels = r.area * static_cast<float>(ob.width()) * static_cast<float>(ob.height());
  constexpr float tile_pixels = OcclusionBuffer::tile_size * OcclusionBuffer::tile_size;
  return pixels >= tile_pixels && pixels < cfg.union_pixels_per_triangle * static_cast<float>(triangles);
}

// Draws clustered object o whole by union coverage: per primitive, the run of its clusters'
// triangles in local_indices with their adjacency (every neighbour inside the run).
void draw_object_union(OcclusionFrame& of, std::uint32_t o) {
  const CullUnits& u = of.c.units;
  const std::int32_t mi = u.object_mesh[o];
  if (mi < 0 || of.c.dyn.state[o] != DynamicState::live || u.triangles[o] > of.budget) return;
  of.budget -= u.triangles[o];
  const Mesh& mesh = of.c.scene->meshes[static_cast<std::size_t>(mi)];
  const glm::mat4 m = of.f.view->view_projection * u.world[o];
  const std::uint64_t tiles = of.ctx.occlusion.stats().tiles_touched;
  const std::uint32_t lc1 = u.mesh_cluster_first[static_cast<std::size_t>(mi) + 1];
  for (std::uint32_t lc = u.mesh_cluster_first[static_cast<std::size_t>(mi)]; lc < lc1;) {
    std::uint32_t end = lc + 1;
    while (end < lc1 && u.local_primitive[end] == u.local_primitive[lc]) ++end;
    const Primitive& p = mesh.primitives[u.local_primitive[lc]];
    const std::uint32_t i0 = u.local_index_begin[lc], i1 = u.local_index_begin[end];
    (void)of.ctx.occlusion.draw(
        m, p.positions, std::span<const std::uint32_t>(u.local_indices.data() + i0, i1 - i0),
        std::span<const std::uint32_t>(u.local_opposite.data() + i0, i1 - i0), OccluderCoverage::union_only);
    lc = end;
  }
  of.charge(OcclusionFrame::union_charge(u.triangles[o]), tiles);
  of.f.stats->occluder_triangles += u.triangles[o];
  ++of.f.stats->occluders_drawn;
  of.ctx.drawn[o] = 1;  // its clusters count as drawn
  of.ctx.occluder_objects.push_back(o);
}

// True when the unit (object, or cluster | cluster_flag) was drawn this frame, itself or as part
// of its whole object.
bool already_drawn(const OcclusionFrame& of, std::uint32_t unit) noexcept {
  if ((unit & cluster_flag) == 0) return of.ctx.drawn[unit] != 0;
  const std::uint32_t k = unit & ~cluster_flag;
  return of.ctx.cluster_drawn[k] != 0 || of.ctx.drawn[of.c.units.clusters[k].object] != 0;
}

// Draws a unit once per frame. A cluster of an object drawn whole by union coverage is drawn as
// that whole, or (OcclusionConfig::union_whole_only) not at all when the whole does not pay.
void draw_unit(OcclusionFrame& of, std::uint32_t unit) {
  if (already_drawn(of, unit)) return;
  if (unit & cluster_flag) {
    const std::uint32_t o = of.c.units.clusters[unit & ~cluster_flag].object;
    if (union_occluder(of, o)) {
      if (of.paying(OcclusionFrame::union_charge(of.c.units.triangles[o]))) draw_object_union(of, o);
      if (of.ctx.drawn[o] != 0 || of.c.config.occlusion.union_whole_only) return;
    }
    draw_cluster(of, unit & ~cluster_flag);
    of.ctx.cluster_drawn[unit & ~cluster_flag] = 1;
  } else {
    draw_object(of, unit);
    of.ctx.drawn[unit] = 1;
  }
}

void sort_front_to_back(ContextImpl& ctx);

// Triangles of a unit (object, or cluster | cluster_flag).
std::uint32_t unit_triangles(const CullUnits& u, std::uint32_t unit) noexcept {
  return (unit & cluster_flag) != 0 ? u.clusters[unit & ~cluster_flag].triangle_count : u.triangles[unit];
}

// Whether a unit found visible is drawn as an occluder: large enough, and drawing still pays.
// Whether a unit with this projected area (fraction of the screen) is large enough to occlude:
// at least min_occluder_area, and not made of triangles much smaller than a buffer pixel.
bool large_enough(const OcclusionConfig& cfg, const CullUnits& u, std::uint32_t unit, float area) noexcept {
  if (area < cfg.min_occluder_area) return false;
  const float pixels = area * static_cast<float>(cfg.width) * static_cast<float>(cfg.height);
  return pixels >= cfg.min_occluder_pixels_per_triangle * static_cast<float>(unit_triangles(u, unit));
}

// A cluster too fine to occlude on its own is still worth it when its object is drawn whole by
// union coverage (and that pays). With union_whole_only, a cluster of such an object is worth
// drawing only as that whole: one cluster at a time, its per-triangle draws cost about three times
// as much per triangle as the union's and cover less, and the pay rule admitted them one small
// cluster after another where it refused the whole (see OcclusionConfig::union_whole_only).
bool worth_drawing(const OcclusionFrame& of, std::uint32_t unit, float area) noexcept {
  const OcclusionConfig& cfg = of.c.config.occlusion;
  if (!cfg.visible_become_occluders) return false;
  const bool cluster = (unit & cluster_flag) != 0;
  const std::uint32_t o = cluster ? of.c.units.clusters[unit & ~cluster_flag].object : unit;
  const auto whole_pays = [&] {
    return of.ctx.drawn[o] == 0 && of.paying(OcclusionFrame::union_charge(of.c.units.triangles[o]));
  };
  if (cluster && cfg.union_whole_only && union_occluder(of, o)) return whole_pays();
  if (of.paying(unit_triangles(of.c.units, unit)) && large_enough(cfg, of.c.units, unit, area)) return true;
  return cluster && union_occluder(of, o) && whole_pays();
}

// Designated occluders and, optionally, last frame's visible set.
void draw_initial_occluders(OcclusionFrame& of) {
  const OcclusionConfig& cfg = of.c.config.occlusion;
  const ViewScratch& vs = *of.f.scratch;
  for (std::uint32_t o : cfg.designated_occluders) {
    if (o < of.ctx.drawn.size()) draw_unit(of, o);
  }
  if (cfg.use_previous_visible && vs.has_previous) {
    for (std::uint32_t o : vs.survivors) {
      if (vs.previous_visible[o]) draw_unit(of, o);
    }
  }
}

// Culls cluster k for occlusion (it was visible so far). `pays`: the cull counts towards the
// occluders' pay rule. Footprint culls do not: they refine the test, not the buffer, and crediting
// them let MetalRoughSpheresNoTextures draw 40% more occluder triangles per view (19k -> 27k, 2x
// the time) for a third of the extra clusters they hide (measured).
void cull_cluster(OcclusionFrame& of, std::uint32_t k, bool pays = true) {
  of.hidden += pays ? 1u : 0u;
  StageCounters& sc = of.f.stats->occlusion;
  of.f.scratch->cluster_reason[k] = CullReason::occlusion;
  ++sc.clusters_culled;
  sc.triangles_culled += of.c.units.clusters[k].triangle_count;
}

// Footprint tests (OcclusionConfig::footprint_tests), for a unit its rectangle did not prove
// hidden: false when the exact projection of its oriented box is hidden. An object's box is its
// local box under its world matrix (its world box is that box's axis-aligned hull); a cluster's is
// the oriented box of its vertices under its object's matrix.
bool object_footprint_visible(const OcclusionFrame& of, std::uint32_t o) {
  if (!of.c.config.occlusion.footprint_tests) return true;
  const CullUnits& u = of.c.units;
  // An unrotated object's box is its world box: its footprint trims only the rectangle's corners
  // (city 10k: 0.4% more buildings culled for 10% more time), so it is not tested again.
  const glm::mat4& m = u.world[o];
  if (m[0].y == 0.0f && m[0].z == 0.0f && m[1].x == 0.0f && m[1].z == 0.0f && m[2].x == 0.0f &&
      m[2].y == 0.0f)
    return true;
  const std::optional<Parallelepiped> box = padded_image(u.local_aabb[o], m);
  return !box || of.ctx.occlusion.parallelepiped_visible(of.f.view->view_projection, *box);
}

bool cluster_footprint_visible(const OcclusionFrame& of, std::uint32_t k) {
  if (!of.c.config.occlusion.footprint_tests) return true;
  const CullUnits& u = of.c.units;
  const std::optional<Parallelepiped> box =
      padded_image(u.local_cluster_obb[u.cluster_local[k]], u.world[u.clusters[k].object]);
  return !box || of.ctx.occlusion.parallelepiped_visible(of.f.view->view_projection, *box);
}

// Triangle tests (OcclusionConfig::triangle_tests), for a cluster its rectangle and footprint did
// not prove hidden: false when each of its triangles is hidden on its own projection.
bool cluster_triangles_visible(const OcclusionFrame& of, std::uint32_t k) {
  if (!of.c.config.occlusion.triangle_tests) return true;
  const CullUnits& u = of.c.units;
  const ClusterInfo& ci = u.clusters[k];
  const Mesh& mesh = of.c.scene->meshes[static_cast<std::size_t>(u.object_mesh[ci.object])];
  const std::uint32_t lc = u.cluster_local[k];
  const std::uint32_t i0 = u.local_index_begin[lc], i1 = u.local_index_begin[lc + 1];
  // A solid primitive's back faces are hidden by its own front faces when the eye is outside it,
  // which its object's box lying wholly beyond the near plane ensures (as for self-occlusion).
  const bool skip_back_faces = ci.solid && classify(of.near_only, u.aabb[ci.object]) == Containment::inside;
  return of.ctx.occlusion.triangles_visible(
      of.f.view->view_projection, u.world[ci.object], mesh.primitives[ci.primitive].positions,
      std::span<const std::uint32_t>(u.local_indices.data() + i0, i1 - i0), skip_back_faces);
}

// Whether a cluster that its rectangle did not prove hidden may be visible on its footprint and
// its triangles.
bool cluster_refined_visible(const OcclusionFrame& of, std::uint32_t k) {
  return cluster_footprint_visible(of, k) && cluster_triangles_visible(of, k);
}

// Whether a unit that its rectangle did not prove hidden may be visible on its footprint (and a
// cluster on its triangles).
bool footprint_visible(const OcclusionFrame& of, std::uint32_t unit) {
  return (unit & cluster_flag) != 0 ? cluster_refined_visible(of, unit & ~cluster_flag)
                                    : object_footprint_visible(of, unit);
}

// The view's projection state shared by the tests of one frame.
struct ProjectionFrame {
  const glm::mat4& vp;
  float near_depth;
  int w, h;
  OcclusionProjection mode;
  [[nodiscard]] ProjectedBox operator()(const Aabb& box) const noexcept {
    return project_box(vp, box, near_depth, w, h, mode);
  }
};

// One object met by the hierarchical walk: tested (its clusters too), drawn as an occluder when
// visible and large enough (or reaching in front of the near plane). Returns true when kept.
// `box` is the object's world box (the walk passes the tree's leaf-order copy, read in order).
bool occlude_object(OcclusionFrame& of, const ProjectionFrame& proj, std::uint32_t o, const Aabb& box) {
  const CullUnits& u = of.c.units;
  const ProjectedBox r = proj(box);
  const std::uint32_t k0 = u.cluster_begin[o], k1 = u.cluster_begin[o + 1];
  // Off screen after rounding: kept, not tested (as in the flat path).
  if (r.offscreen) return true;
  const bool rect_visible = r.crosses_near || of.ctx.occlusion.rect_visible(r.rect, r.nearest);
  if (!rect_visible || (!r.crosses_near && !object_footprint_visible(of, o))) {
    of.hidden += rect_visible ? 0u : 1u;  // as cull_cluster(): footprint culls do not pay
    return false;                         // its clusters are culled with it
  }
  if (k0 == k1) {
    if (r.crosses_near ? of.paying(u.triangles[o]) : worth_drawing(of, o, r.area)) draw_unit(of, o);
    return true;
  }
  // Its inner box first, for its own back clusters and what lies behind it. Then the clusters
  // front to back (a clustered object is often a whole level): those reaching in front of the
  // near plane are drawn first, the others tested in depth order and drawn when visible.
  draw_inner_box(of, o, r);
  ContextImpl& ctx = of.ctx;
  bool any = false;
  ctx.occludees.clear();
  for (std::uint32_t k = k0; k < k1; ++k) {
    if (of.f.scratch->cluster_reason[k] != CullReason::visible) continue;
    const ProjectedBox rk = proj(u.clusters[k].aabb);
    if (rk.crosses_near || rk.offscreen) {
      any = true;
      if (rk.crosses_near && of.paying(u.clusters[k].triangle_count)) draw_unit(of, k | cluster_flag);
      continue;
    }
    ctx.occludees.push_back(occludee(rk.nearest, k | cluster_flag, rk));
  }
  sort_front_to_back(ctx);
  for (const ContextImpl::Occludee& q : ctx.occludees) {
    const std::uint32_t k = q.unit & ~cluster_flag;
    const bool rect_hidden = !ctx.occlusion.rect_visible(OcclusionRect{q.x0, q.y0, q.x1, q.y1}, q.key);
    if (rect_hidden || !cluster_refined_visible(of, k)) {
      cull_cluster(of, k, rect_hidden);
      continue;
    }
    any = true;
    if (worth_drawing(of, q.unit, q.area)) draw_unit(of, q.unit);
  }
  return any;
}

// OcclusionConfig::retest_kept_clusters: the kept clusters of object o tested again on their
// rectangles against the finished buffer. Returns whether a cluster of o may still be visible
// (one reaching in front of the near plane or off screen always is). Refined tests (footprint,
// triangles) are not repeated: on the shared scenes they added 3-50% to the stage's time for a
// third as many clusters again.
bool retest_clusters(OcclusionFrame& of, const ProjectionFrame& proj, std::uint32_t o) {
  const CullUnits& u = of.c.units;
  bool any = false;
  for (std::uint32_t k = u.cluster_begin[o]; k < u.cluster_begin[o + 1]; ++k) {
    if (of.f.scratch->cluster_reason[k] != CullReason::visible) continue;
    const ProjectedBox rk = proj(u.clusters[k].aabb);
    if (!rk.crosses_near && !rk.offscreen && !of.ctx.occlusion.rect_visible(rk.rect, rk.nearest)) {
      cull_cluster(of, k, false);  // the frame's draws are over: nothing left to pay for
    } else {
      any = true;
    }
  }
  return any;
}

// The walks' second look (retest_clusters()) at every kept clustered survivor: an object left
// with no visible cluster is culled with them (unit_state 3).
void retest_kept(OcclusionFrame& of, const ProjectionFrame& proj) {
  if (!of.c.config.occlusion.retest_kept_clusters) return;
  const CullUnits& u = of.c.units;
  for (const std::uint32_t o : of.f.scratch->survivors) {
    if (of.ctx.unit_state[o] != 2 || u.cluster_begin[o] == u.cluster_begin[o + 1]) continue;
    if (!retest_clusters(of, proj, o)) of.ctx.unit_state[o] = 3;
  }
}

// Squared distance from `eye` to box `b` (0 inside): the walks' nearest-first key.
float box_distance2(const Aabb& b, const glm::vec3& eye) noexcept {
  const glm::vec3 d = glm::max(glm::max(b.min - eye, eye - b.max), glm::vec3(0.0f));
  return glm::dot(d, d);
}

// An object met by a walk, with its nearest-first key.
struct NearObject {
  float distance2;
  std::uint32_t object;
};

// Sorts objects nearest first (ties by id, so the order is deterministic).
void sort_nearest(NearObject* objects, std::uint32_t count) {
  std::sort(objects, objects + count, [](const NearObject& a, const NearObject& b) {
    return a.distance2 < b.distance2 || (a.distance2 == b.distance2 && a.object < b.object);
  });
}

// The end of a hierarchical walk: survivors it kept (unit_state 2) stay; the others (hidden
// themselves, or never reached because an ancestor node was hidden) are culled with their
// clusters. unit_state is reset for the next frame.
void cull_unreached(OcclusionFrame& of) {
  ContextImpl& ctx = of.ctx;
  ViewScratch& vs = *of.f.scratch;
  const CullUnits& u = of.c.units;
  StageCounters& sc = of.f.stats->occlusion;
  sc.objects_culled += compact_survivors(vs, [&](std::uint32_t o, bool) {
    const bool kept = ctx.unit_state[o] == 2;
    ctx.unit_state[o] = 0;
    if (kept) return true;
    const std::uint32_t k0 = u.cluster_begin[o], k1 = u.cluster_begin[o + 1];
    if (k0 == k1) sc.triangles_culled += u.triangles[o];
    for (std::uint32_t k = k0; k < k1; ++k) {
      if (vs.cluster_reason[k] == CullReason::visible) cull_cluster(of, k);
    }
    of.f.objects[o] = CullReason::occlusion;
    return false;
  });
}

// Hierarchical occludee tests: the nodes the BVH fast path found in the frustum (its stamps),
// nearer child first, each node box tested against the buffer before its subtree (a node box
// contains its objects' boxes, so a hidden node hides all of them), visible units drawn as
// occluders as they are met, so what lies behind them meets a fuller buffer. Survivors never
// reached lie in hidden subtrees: every survivor's ancestors were stamped by the fast path.
void occlude_hierarchically(OcclusionFrame& of, const FlatBvh& t, const ProjectionFrame& proj) {
  ContextImpl& ctx = of.ctx;
  ViewScratch& vs = *of.f.scratch;
  const CullUnits& u = of.c.units;
  for (std::uint32_t o : vs.survivors) ctx.unit_state[o] = 1;
  const std::uint32_t visited = vs.bvh_stamp;
  const glm::vec3 eye = of.f.view->eye;
  const auto distance2 = [&](const Aabb& b) { return box_distance2(b, eye); };
  struct Item {
    std::uint32_t node;
    bool inside;  // an ancestor was inside the frustum: every node below survives
  };
  Item stack[Bvh::stack_capacity];
  std::size_t top = 0;
  stack[top++] = {0u, false};
  while (top > 0) {
    const Item it = stack[--top];
    const std::uint32_t s = vs.node_stamp[it.node];
    if (!it.inside && s != visited && s != visited + 1) continue;  // outside the frustum
    const bool inside = it.inside || s == visited + 1;
    const BvhNode& nd = t.nodes[it.node];
    const ProjectedBox pb = proj(nd.box);
    if (pb.offscreen) {
      // Kept after rounding, as single objects are (rare: the frustum stage kept it).
      for (std::uint32_t i = t.range_begin[it.node]; i < t.range_end[it.node]; ++i) {
        if (ctx.unit_state[t.ids[i]] == 1) ctx.unit_state[t.ids[i]] = 2;
      }
      continue;
    }
    if (!pb.crosses_near && !ctx.occlusion.rect_visible(pb.rect, pb.nearest)) {
      of.hidden += t.range_end[it.node] - t.range_begin[it.node];  // hidden subtree
      continue;
    }
    if (nd.count > 0) {
      // The leaf's survivors nearest first (a leaf holds several objects), so the near ones are
      // drawn before the far ones are tested, as between subtrees.
      NearObject order[64];
      std::uint32_t n = 0;
      for (std::uint32_t i = nd.first; i < nd.first + nd.count; ++i) {
        if (!(t.ex[i] >= 0.0f)) continue;  // emptied slot: its id is elsewhere now, or removed
        const std::uint32_t o = t.ids[i];
        if (ctx.unit_state[o] != 1) continue;
        if (n == std::size(order)) {  // a leaf larger than any the builder makes: in slot order
          if (occlude_object(of, proj, o, u.aabb[o])) ctx.unit_state[o] = 2;
          continue;
        }
        order[n++] = {distance2(u.aabb[o]), o};
      }
      sort_nearest(order, n);
      // Each object's own world box (the tree keeps no min/max copy: refit reads these).
      for (std::uint32_t k = 0; k < n; ++k) {
        if (occlude_object(of, proj, order[k].object, u.aabb[order[k].object]))
          ctx.unit_state[order[k].object] = 2;
      }
      continue;
    }
    if (top + 2 > Bvh::stack_capacity) {
      // Cannot happen within the depth limit; keep the subtree (conservative).
      for (std::uint32_t i = t.range_begin[it.node]; i < t.range_end[it.node]; ++i) {
        if (ctx.unit_state[t.ids[i]] == 1) ctx.unit_state[t.ids[i]] = 2;
      }
      continue;
    }
    const std::uint32_t a = it.node + 1u, b = nd.first;
    const bool a_first = distance2(t.nodes[a].box) <= distance2(t.nodes[b].box);
    stack[top++] = {a_first ? b : a, inside};  // farther child below, popped second
    stack[top++] = {a_first ? a : b, inside};
  }
  // Survivors outside this tree (the BVH's moving tree and side list) lie under no stamped node:
  // each is tested on its own, against the buffer the walk filled.
  for (const std::uint32_t o : vs.survivors) {
    if (ctx.unit_state[o] == 1 && !t.holds(o) && occlude_object(of, proj, o, u.aabb[o]))
      ctx.unit_state[o] = 2;
  }
  retest_kept(of, proj);
  cull_unreached(of);
}

// Hierarchical occludee tests on a loose octree or quadtree, KD-tree or BSP, through its
// front-to-back visitor interface: nodes nearest first, each node's box (loose box, or content
// box: it contains every object box below it) tested against the buffer before its subtree,
// objects drawn as occluders as they are met, as occlude_hierarchically() does for the BVH. Nodes
// the frustum traversal found outside (ViewScratch::tree_stamp) are pruned: no survivor lies only
// below them (a survivor was emitted from a node whose every ancestor was classified not outside,
// or lies below an inside node and was not classified). So a survivor the walk never reaches lies
// below a hidden node. Survivors not in the tree (added, moved or too large for it: side list,
// detached, overflow) are tested one by one after the walk.
template <class Tree>
void occlude_ordered(OcclusionFrame& of, const Tree& tree, const ProjectionFrame& proj) {
  ContextImpl& ctx = of.ctx;
  ViewScratch& vs = *of.f.scratch;
  const CullUnits& u = of.c.units;
  const DynamicState& d = of.c.dyn;
  for (std::uint32_t o : vs.survivors) ctx.unit_state[o] = 1;
  // A node's objects come right after it, before its children: each node's are buffered and
  // processed nearest first when the walk moves on (as a BVH leaf's are), so that the nearer
  // ones are drawn before the farther ones are tested.
  struct Walker {
    OcclusionFrame& of;
    const ProjectionFrame& proj;
    const std::uint32_t* stamp;
    std::uint32_t outside;
    NearObject pending[64];
    std::uint32_t count{0};
    void flush() {
      sort_nearest(pending, count);
      for (std::uint32_t i = 0; i < count; ++i) {
        const std::uint32_t o = pending[i].object;
        of.ctx.unit_state[o] = occlude_object(of, proj, o, of.c.units.aabb[o]) ? 2 : 3;
      }
      count = 0;
    }
    bool enter(NodeIndex n, const Aabb& box) {
      flush();
      if (stamp[n] == outside) return false;
      const ProjectedBox pb = proj(box);
      if (pb.offscreen || pb.crosses_near || of.ctx.occlusion.rect_visible(pb.rect, pb.nearest)) return true;
      ++of.hidden;  // a hidden subtree, credited to the pay rule as one unit
      return false;
    }
    bool visit(PrimitiveId o) {
      if (of.ctx.unit_state[o] != 1) return true;
      if (count == std::size(pending)) flush();
      pending[count++] = {box_distance2(of.c.units.aabb[o], of.f.view->eye), o};
      of.ctx.unit_state[o] = 4;  // pending: met once
      return true;
    }
  };
  Walker walker{of, proj, vs.tree_stamp.data(), vs.tree_stamp_value + 1u, {}, 0};
  tree.front_to_back(of.f.view->eye, walker, ctx.query_scratch);
  walker.flush();
  const auto in_tree = [&](std::uint32_t o) {
    return o < d.tree_ref.size() && d.tree_ref[o] != no_index && d.tree_ref[o] != DynamicState::overflow &&
           !(o < d.detached.size() && d.detached[o] != 0) &&
           !(o < d.side_pos.size() && d.side_pos[o] != no_index);
  };
  for (const std::uint32_t o : vs.survivors) {
    if (ctx.unit_state[o] == 1 && !in_tree(o))
      ctx.unit_state[o] = occlude_object(of, proj, o, u.aabb[o]) ? 2 : 3;
  }
  retest_kept(of, proj);
  cull_unreached(of);
}

// Front to back by (nearest depth, unit): keys are > near plane >= 0, as depth_sort() needs.
void sort_front_to_back(ContextImpl& ctx) {
  using Occludee = ContextImpl::Occludee;
  ctx.occludee_sort_buffer.resize(ctx.occludees.size());  // capacity reserved: never reallocates
  const std::span<Occludee> sorted = depth_sort(
      std::span<Occludee>(ctx.occludees), std::span<Occludee>(ctx.occludee_sort_buffer),
      std::span<std::uint32_t>(ctx.occludee_buckets), [](const Occludee& o) { return o.key; },
      [](const Occludee& o) { return o.unit; });
  if (sorted.data() != ctx.occludees.data()) ctx.occludees.swap(ctx.occludee_sort_buffer);
}

void run_occlusion_pass(const CullerImpl& c, ContextImpl& ctx, StageFrame& f, std::uint64_t allowance) {
  ctx.occluder_objects.clear();
  ctx.occluder_clusters.clear();
  const OcclusionConfig& cfg = c.config.occlusion;
  const CullUnits& u = c.units;
  ViewScratch& vs = *f.scratch;
  const glm::mat4& vp = f.view->view_projection;
  // Depth of the near plane: clip w = n for a perspective matrix (the near plane's distance at
  // the eye is -n, unit normal along the view axis); w' = 1/4 orthographic. The margin keeps
  // geometry grazing the near plane out of the occluders and never culls a box touching it.
  const OcclusionProjection mode = occlusion_projection(vp, f.view->depth);
  const float near_depth =
      std::max(mode == OcclusionProjection::perspective ? -f.frustum.distance(frustum_near_plane, f.view->eye)
                                                        : 0.25f,
               std::numeric_limits<float>::min()) *
      (1.0f + 1e-5f);
  const int w = cfg.width, h = cfg.height;
  OcclusionFrame of{c, ctx, f, cfg.max_occluder_triangles, allowance};
  (void)of.near_only.add(f.frustum.planes[frustum_near_plane]);
  (void)ctx.occlusion.begin(near_depth, mode);
  ctx.occlusion_ran = true;
  std::fill(ctx.drawn.begin(), ctx.drawn.end(), 0);
  std::fill(ctx.cluster_drawn.begin(), ctx.cluster_drawn.end(), 0);
  const bool stamped = vs.bvh_stamp_valid;
  vs.bvh_stamp_valid = false;
  if (cfg.hierarchical && stamped && c.spatial && !c.spatial->flat_bvh.nodes.empty() &&
      vs.node_stamp.size() == c.spatial->flat_bvh.nodes.size()) {
    draw_initial_occluders(of);
    occlude_hierarchically(of, c.spatial->flat_bvh, ProjectionFrame{vp, near_depth, w, h, mode});
    return;
  }
  const bool tree_stamped = vs.tree_stamp_valid;
  vs.tree_stamp_valid = false;
  if (cfg.hierarchical && tree_stamped && c.spatial) {
    bool walked = false;
    visit_spatial_index(*c.spatial, [&](const auto& index) {
      const std::size_t nodes = ordered_tree_nodes(index);
      if constexpr (!std::is_same_v<std::decay_t<decltype(index)>, Bvh>) {
        if (nodes == 0 || vs.tree_stamp.size() < nodes) return;
        draw_initial_occluders(of);
        occlude_ordered(of, index, ProjectionFrame{vp, near_depth, w, h, mode});
        walked = true;
      }
    });
    if (walked) return;
  }

  // Occludees (front to back) and occluder candidates by projected area; objects reaching in
  // front of the near plane are candidates first (never occludees).
  ctx.occludees.clear();
  ctx.candidates.clear();
  // Units: objects without clusters, or the clusters of clustered objects (a clustered object is
  // often a whole level: its clusters are the occluders worth drawing, not all of it).
  const auto add_candidate = [&](std::uint32_t unit, const ProjectedBox& r) {
    if (r.crosses_near) {
      ctx.candidates.push_back(occludee(near_candidate_key, unit, r));
    } else if (!r.offscreen && large_enough(cfg, u, unit, r.area)) {
      ctx.candidates.push_back(occludee(-r.area, unit, r));
    }
  };
  for (std::uint32_t o : vs.survivors) {
    const std::uint32_t k0 = u.cluster_begin[o], k1 = u.cluster_begin[o + 1];
    if (k0 == k1) {
      const ProjectedBox r = project_box(vp, u.aabb[o], near_depth, w, h, mode);
      add_candidate(o, r);
      if (!r.crosses_near && !r.offscreen) ctx.occludees.push_back(occludee(r.nearest, o, r));
      continue;
    }
    for (std::uint32_t k = k0; k < k1; ++k) {
      if (vs.cluster_reason[k] != CullReason::visible) continue;
      const ProjectedBox rk = project_box(vp, u.clusters[k].aabb, near_depth, w, h, mode);
      add_candidate(k | cluster_flag, rk);
      if (!rk.crosses_near && !rk.offscreen)
        ctx.occludees.push_back(occludee(rk.nearest, k | cluster_flag, rk));
    }
  }
  sort_front_to_back(ctx);
  // Initial occluders: designated, last frame's visible set, the inner boxes of clustered
  // objects (a few planes each), then the largest units on screen.
  draw_initial_occluders(of);
  for (std::uint32_t o : vs.survivors) {
    if (cfg.inner_boxes && inner_box_of(u, o) != no_index)
      draw_inner_box(of, o, project_box(vp, u.aabb[o], near_depth, w, h, mode));
  }
  const std::size_t k_first = std::min<std::size_t>(ctx.candidates.size(), cfg.max_occluders);
  if (k_first > 0) {
    // Largest projected area first (key = -area).
    std::nth_element(ctx.candidates.begin(),
                     ctx.candidates.begin() + static_cast<std::ptrdiff_t>(k_first - 1), ctx.candidates.end(),
                     [](const ContextImpl::Occludee& a, const ContextImpl::Occludee& b) {
                       return a.key < b.key || (a.key == b.key && a.unit < b.unit);
                     });
    for (std::size_t i = 0; i < k_first; ++i) draw_unit(of, ctx.candidates[i].unit);
  }

  // Front-to-back tests in batches; visible units become occluders after each batch.
  StageCounters& sc = f.stats->occlusion;
  ctx.occluders.clear();
  const std::size_t total = ctx.occludees.size();
  for (std::size_t b0 = 0; b0 < total; b0 += cfg.batch_size) {
    const std::size_t b1 = std::min<std::size_t>(total, b0 + cfg.batch_size);
    for (std::size_t i = b0; i < b1; ++i) {
      const ContextImpl::Occludee& r = ctx.occludees[i];  // projected once, above
      const std::uint32_t unit = r.unit;
      const bool is_cluster = (unit & cluster_flag) != 0;
      const std::uint32_t id = unit & ~cluster_flag;
      const OcclusionRect rect{r.x0, r.y0, r.x1, r.y1};
      // NON-CONSERVATIVE when fragment_threshold > 0 (opt-in): fewer open pixels than that cull.
      const bool rect_hidden = cfg.fragment_threshold > 0
                                   ? ctx.occlusion.count_visible_pixels(rect, r.key, cfg.fragment_threshold) <
                                         cfg.fragment_threshold
                                   : !ctx.occlusion.rect_visible(rect, r.key);
      if (rect_hidden || (cfg.fragment_threshold == 0 && !footprint_visible(of, unit))) {
        if (is_cluster) {
          cull_cluster(of, id, rect_hidden);
        } else {
          of.hidden += rect_hidden ? 1u : 0u;  // as cull_cluster(): footprint culls do not pay
          f.objects[id] = CullReason::occlusion;
        }
        continue;
      }
      if (worth_drawing(of, unit, r.area) && !already_drawn(of, unit)) {
        ctx.occluders.push_back(unit);
      }
    }
    if (of.budget > 0) {
      for (std::uint32_t unit : ctx.occluders) draw_unit(of, unit);
    }
    ctx.occluders.clear();
  }
  // The second look (OcclusionConfig::retest_kept_clusters): the kept clusters against the
  // finished buffer, on the rectangles projected above.
  if (cfg.retest_kept_clusters) {
    for (const ContextImpl::Occludee& r : ctx.occludees) {
      if ((r.unit & cluster_flag) == 0) continue;
      const std::uint32_t k = r.unit & ~cluster_flag;
      if (vs.cluster_reason[k] == CullReason::visible &&
          !ctx.occlusion.rect_visible(OcclusionRect{r.x0, r.y0, r.x1, r.y1}, r.key))
        cull_cluster(of, k, false);
    }
  }
  // Objects: culled when every remaining cluster was culled (clustered) or the object itself was.
  sc.objects_culled += compact_survivors(vs, [&](std::uint32_t o, bool) {
    const std::uint32_t k0 = u.cluster_begin[o], k1 = u.cluster_begin[o + 1];
    if (k0 == k1) {
      if (f.objects[o] == CullReason::occlusion) {
        sc.triangles_culled += u.triangles[o];
        return false;
      }
      return true;
    }
    // Clusters crossing the near plane or off screen were not occludees: they stay visible.
    for (std::uint32_t k = k0; k < k1; ++k) {
      if (vs.cluster_reason[k] == CullReason::visible) return true;
    }
    f.objects[o] = CullReason::occlusion;
    return false;
  });
}

}  // namespace

// The temporal rest around the pass (OcclusionConfig::futile_frames): where drawing occluders
// hides next to nothing frame after frame (open terrain, the sky, a single room's walls seen from
// inside), its whole cost is lost; resting keeps every survivor, which is always conservative.
void run_occlusion_stage(const CullerImpl& c, ContextImpl& ctx, StageFrame& f) {
  const OcclusionConfig& cfg = c.config.occlusion;
  ViewScratch& vs = *f.scratch;
  ViewScratch::OcclusionRest& rest = vs.occlusion_rest;
  const glm::vec3 forward{f.frustum.planes[frustum_near_plane]};  // unit normal, into the view
  // Self-occlusion needs no buffer: it runs on resting frames too, and its culls do not count
  // towards the buffer's futility (a lone sphere would otherwise never let the buffer rest).
  if (cfg.self_occlusion) cull_self_occluded(c, f);
  const std::size_t survivors = vs.survivors.size();
  const std::size_t change =
      survivors > rest.survivors ? survivors - rest.survivors : rest.survivors - survivors;
  // Futile probes beyond the first futile_frames: each doubles the rest and the turn that ends it.
  const auto doublings = [&] {
    return std::min({rest.futile - std::min(rest.futile, cfg.futile_frames), cfg.max_rest_doublings, 16u});
  };
  if (cfg.futile_frames > 0 && rest.rest_left > 0) {
    const float degrees = std::min(180.0f, cfg.reprobe_degrees * static_cast<float>(1u << doublings()));
    const bool turned = glm::dot(forward, rest.forward) < std::cos(glm::radians(degrees));
    if (!turned && 4 * change <= rest.survivors) {
      --rest.rest_left;
      ctx.occluder_objects.clear();
      ctx.occluder_clusters.clear();
      ctx.occlusion_ran = false;
      vs.bvh_stamp_valid = false;
      f.stats->occlusion_rested = true;
      return;
    }
    rest.rest_left = 0;
  }
  // The pay rule across frames (OcclusionConfig::futile_halvings): while a still view gathers the
  // futile frames that start a rest, each frame's free allowance is halved futile_halvings times
  // per futile frame before it, since drawing there just hid next to nothing. Probes after a rest
  // (and turned views) get the whole allowance: they test whether the view has changed.
  std::uint64_t allowance = cfg.occluder_free_triangles;
  if (cfg.futile_frames > 0 && rest.futile > 0 && rest.futile < cfg.futile_frames &&
      4 * change <= rest.survivors &&
      glm::dot(forward, rest.forward) >= std::cos(glm::radians(cfg.reprobe_degrees))) {
    allowance >>=
        std::min<std::uint64_t>(std::uint64_t{rest.futile} * std::min(cfg.futile_halvings, 16u), 63);
  }
  StageCounters& sc = f.stats->occlusion;
  const std::uint64_t culled_before = sc.objects_culled + sc.clusters_culled;
  // Few units to test, little to gain (OcclusionConfig::occluder_free_triangles_per_unit): the
  // units this pass meets, those self-occlusion culled left out.
  if (cfg.occluder_free_triangles_per_unit > 0) {
    const std::uint64_t units = sc.objects_tested + sc.clusters_tested - culled_before;
    allowance =
        std::min<std::uint64_t>(allowance, std::uint64_t{cfg.occluder_free_triangles_per_unit} * units);
  }
  run_occlusion_pass(c, ctx, f, allowance);
  if (cfg.futile_frames == 0) return;
  const auto culled = static_cast<double>(sc.objects_culled + sc.clusters_culled - culled_before);
  // Units the pass met: those self-occlusion culled (all of culled_before) are left out.
  const auto tested = static_cast<double>(sc.objects_tested + sc.clusters_tested - culled_before);
  rest.futile =
      culled <= static_cast<double>(cfg.futile_fraction) * tested ? std::min(rest.futile + 1, 1u << 30) : 0;
  if (rest.futile >= cfg.futile_frames) {
    rest.rest_left = static_cast<std::uint32_t>(
        std::min<std::uint64_t>(std::uint64_t{cfg.rest_frames} << doublings(), 0xffffffffu));
  }
  rest.forward = forward;
  rest.survivors = survivors;
}

}  // namespace cullkit::detail
