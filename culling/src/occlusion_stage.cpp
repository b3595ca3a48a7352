// Occlusion stage: occluders drawn depth-only and conservatively into the context's
// OcclusionBuffer (raster/occlusion_buffer.hpp: whole-pixel coverage, watertight across shared
// edges, near-crossing triangles drawn beyond the near plane), and occludees (objects, or the
// clusters of clustered objects) tested front to back with the screen rectangle of their box and
// its nearest depth. Units found visible are drawn as occluders for what lies behind them,
// batch by batch.
//
// Conservativeness: the buffer only ever holds depths behind which drawn geometry covers the
// whole pixel; an occludee is culled only when its nearest possible depth lies behind every
// pixel of a rectangle covering its whole projection (plus a pixel of margin), with a relative
// depth margin of 1e-5. Boxes reaching in front of the near plane are never culled, but they are
// occluders like any other. fragment_threshold > 0 is the opt-in exception.
//
// Orthographic views: the buffer measures depth as w' = 1 / (4 - t) (OcclusionProjection), so
// occluders and occludees are compared on the same strictly increasing depth.
#include "culler_impl.hpp"

#include <cullkit/culling/depth_sort.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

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
  std::uint64_t budget;
};

void draw_object(OcclusionFrame& of, std::uint32_t o) {
  const Scene& scene = *of.c.scene;
  const CullUnits& u = of.c.units;
  const NodeId node = u.node[o];
  const std::int32_t mi = scene.graph.mesh(node);
  const Mesh& mesh = scene.meshes[static_cast<std::size_t>(mi)];
  const glm::mat4 m = of.f.view->view_projection * scene.graph.world(node);
  const std::uint32_t prim0 = u.mesh_prim_begin[static_cast<std::size_t>(mi)];
  for (std::size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
    const Primitive& p = mesh.primitives[pi];
    if (p.triangle_count() > of.budget) return;
    of.budget -= p.triangle_count();
    const std::uint32_t at = u.prim_opposite_begin[prim0 + pi];
    const std::span<const std::uint32_t> opposite =
        at == no_index ? std::span<const std::uint32_t>()
                       : std::span<const std::uint32_t>(u.prim_opposite.data() + at, p.indices.size());
    (void)of.ctx.occlusion.draw(m, p.positions, p.indices, opposite);
    of.f.stats->occluder_triangles += p.triangle_count();
  }
  ++of.f.stats->occluders_drawn;
  of.ctx.occluder_objects.push_back(o);  // reserved for every object: never reallocates
}

void draw_cluster(OcclusionFrame& of, std::uint32_t k) {
  const CullUnits& u = of.c.units;
  const ClusterInfo& ci = u.clusters[k];
  if (ci.triangle_count > of.budget) return;
  of.budget -= ci.triangle_count;
  const Scene& scene = *of.c.scene;
  const NodeId node = u.node[ci.object];
  const Mesh& mesh = scene.meshes[static_cast<std::size_t>(scene.graph.mesh(node))];
  const Primitive& p = mesh.primitives[ci.primitive];
  const std::uint32_t lc = u.cluster_local[k];
  const std::uint32_t i0 = u.local_index_begin[lc], i1 = u.local_index_begin[lc + 1];
  const glm::mat4 m = of.f.view->view_projection * scene.graph.world(node);
  (void)of.ctx.occlusion.draw(m, p.positions, std::span<const std::uint32_t>(u.local_indices.data() + i0, i1 - i0),
                              std::span<const std::uint32_t>(u.local_opposite.data() + i0, i1 - i0));
  of.f.stats->occluder_triangles += ci.triangle_count;
  ++of.f.stats->occluders_drawn;
  of.ctx.occluder_clusters.push_back(k);  // reserved for every cluster
}

// True when the unit (object, or cluster | cluster_flag) was drawn this frame, itself or as part
// of its whole object.
bool already_drawn(const OcclusionFrame& of, std::uint32_t unit) noexcept {
  if ((unit & cluster_flag) == 0) return of.ctx.drawn[unit] != 0;
  const std::uint32_t k = unit & ~cluster_flag;
  return of.ctx.cluster_drawn[k] != 0 || of.ctx.drawn[of.c.units.clusters[k].object] != 0;
}

// Draws a unit once per frame.
void draw_unit(OcclusionFrame& of, std::uint32_t unit) {
  if (already_drawn(of, unit)) return;
  if (unit & cluster_flag) {
    draw_cluster(of, unit & ~cluster_flag);
    of.ctx.cluster_drawn[unit & ~cluster_flag] = 1;
  } else {
    draw_object(of, unit);
    of.ctx.drawn[unit] = 1;
  }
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

}  // namespace

void run_occlusion_stage(const CullerImpl& c, ContextImpl& ctx, StageFrame& f) {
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
  OcclusionFrame of{c, ctx, f, cfg.max_occluder_triangles};
  (void)ctx.occlusion.begin(near_depth, mode);
  ctx.occlusion_ran = true;
  std::fill(ctx.drawn.begin(), ctx.drawn.end(), 0);
  std::fill(ctx.cluster_drawn.begin(), ctx.cluster_drawn.end(), 0);

  // Occludees (front to back) and occluder candidates by projected area; objects reaching in
  // front of the near plane are candidates first (never occludees).
  ctx.occludees.clear();
  ctx.candidates.clear();
  // Units: objects without clusters, or the clusters of clustered objects (a clustered object is
  // often a whole level: its clusters are the occluders worth drawing, not all of it).
  const auto add_candidate = [&](std::uint32_t unit, const ProjectedBox& r) {
    if (r.crosses_near) {
      ctx.candidates.push_back(occludee(near_candidate_key, unit, r));
    } else if (!r.offscreen && r.area >= cfg.min_occluder_area) {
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
      if (!rk.crosses_near && !rk.offscreen) ctx.occludees.push_back(occludee(rk.nearest, k | cluster_flag, rk));
    }
  }
  sort_front_to_back(ctx);
  // Initial occluders: designated, last frame's visible set, then the largest on screen.
  for (std::uint32_t o : cfg.designated_occluders) {
    if (o < ctx.drawn.size()) draw_unit(of, o);
  }
  if (cfg.use_previous_visible && vs.has_previous) {
    for (std::uint32_t o : vs.survivors) {
      if (vs.previous_visible[o]) draw_unit(of, o);
    }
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
  std::fill(ctx.cluster_alive.begin(), ctx.cluster_alive.end(), 0u);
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
      const bool occluded = cfg.fragment_threshold > 0
                                ? ctx.occlusion.count_visible_pixels(rect, r.key, cfg.fragment_threshold) <
                                      cfg.fragment_threshold
                                : !ctx.occlusion.rect_visible(rect, r.key);
      if (occluded) {
        if (is_cluster) {
          vs.cluster_reason[id] = CullReason::occlusion;
          ++sc.clusters_culled;
          sc.triangles_culled += u.clusters[id].triangle_count;
        } else {
          f.objects[id] = CullReason::occlusion;
        }
        continue;
      }
      if (is_cluster) ++ctx.cluster_alive[u.clusters[id].object];
      if (cfg.visible_become_occluders && r.area >= cfg.min_occluder_area && !already_drawn(of, unit)) {
        ctx.occluders.push_back(unit);
      }
    }
    if (of.budget > 0) {
      for (std::uint32_t unit : ctx.occluders) draw_unit(of, unit);
    }
    ctx.occluders.clear();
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

}  // namespace cullkit::detail
