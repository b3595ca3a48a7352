// Occlusion stage: occluders drawn depth-only and inner-conservatively into a small farthest-depth
// buffer (raster/conservative_depth), a Hi-Z max pyramid over it, and occludees (objects, or the
// clusters of clustered objects) tested front to back with the screen rectangle of their box and
// its nearest view depth. Units found visible are drawn as occluders for what lies behind them,
// batch by batch.
//
// Conservativeness: the buffer only ever holds depths behind which real geometry covers the whole
// pixel; an occludee is culled only when its nearest possible depth lies behind the maximum of
// the pyramid over a rectangle covering its whole projection (plus a pixel of margin), with a
// relative depth margin of 1e-5. Boxes reaching in front of the near plane are never culled.
// fragment_threshold > 0 is the opt-in exception.
//
// Orthographic views: clip w is 1 everywhere, so w carries no depth. The normalised depth
// t = (z_ndc + 1) / 2 (standard) or 1 - z_ndc (reversed-Z), 0 at the near plane and 1 at the far
// plane, is affine in world space and therefore in screen space; the stage stores
// w' = 1 / (4 - t) instead (strictly increasing in t, so farther = larger as before, and 1/w' is
// affine in screen space, which is exactly what the inner-conservative rasterizer interpolates).
// Occluder vertices are re-encoded as (x_ndc w', y_ndc w', w') and drawn with a matrix that maps
// them to clip (x, y, 0, w'); occludee boxes use the same encoding for their nearest depth. The
// near plane is w' = 1/4; vertices past t = 3.5 (far behind the far plane) are skipped.
#include "culler_impl.hpp"

#include <cullkit/culling/depth_sort.hpp>
#include <cullkit/raster/conservative_depth.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cullkit::detail {
namespace {

constexpr std::uint32_t cluster_flag = 0x80000000u;

struct ScreenRect {
  int x0, y0, x1, y1;
  float nearest_w;
  float area;  // fraction of the screen
  bool crosses_near;
  bool offscreen;
};

// Orthographic depth encoding (see the file comment): w' = 1 / (4 - t), or -1 (rejected by
// every near test) when t is non-finite or past 3.5.
constexpr float ortho_near_w = 0.25f;
inline float ortho_encoded_w(float z_ndc, DepthConvention depth) noexcept {
  const float t = depth == DepthConvention::standard ? (z_ndc + 1.0f) * 0.5f : 1.0f - z_ndc;
  if (!(t < 3.5f)) return -1.0f;
  return 1.0f / (4.0f - t);
}

// The depth this stage stores for a clip-space point: w (perspective) or w' (orthographic).
struct DepthEncoding {
  bool ortho;
  DepthConvention depth;
  [[nodiscard]] float operator()(const glm::vec4& c) const noexcept {
    return ortho ? ortho_encoded_w(c.z / c.w, depth) : c.w;
  }
};

// The corners are vp * min plus the sums of the matrix columns scaled by the box extent (one
// matrix product and adds instead of eight products). The rounding differs from eight full
// products by a few ulp of the largest term; the pixel margin and the 1e-5 relative depth margin
// of the test are orders of magnitude wider. A non-finite extent gives a non-finite w, which
// counts as crossing the near plane (never culled). The corners are computed as eight-lane
// arrays with no early exit, so the compiler vectorises the loops (SSE: two lanes of four).
ScreenRect project_box(const glm::mat4& vp, const Aabb& b, float near_w, int w, int h,
                       DepthEncoding enc) noexcept {
  ScreenRect r{0, 0, 0, 0, std::numeric_limits<float>::infinity(), 0.0f, false, false};
  const glm::vec4 base = vp * glm::vec4(b.min, 1.0f);
  const glm::vec4 ex = vp[0] * (b.max.x - b.min.x);
  const glm::vec4 ey = vp[1] * (b.max.y - b.min.y);
  const glm::vec4 ez = vp[2] * (b.max.z - b.min.z);
  float cx[8], cy[8], cz[8], cw[8], d[8];
  for (int i = 0; i < 8; ++i) {
    const float mx = (i & 1) ? 1.0f : 0.0f, my = (i & 2) ? 1.0f : 0.0f, mz = (i & 4) ? 1.0f : 0.0f;
    cx[i] = base.x + mx * ex.x + my * ey.x + mz * ez.x;
    cy[i] = base.y + mx * ex.y + my * ey.y + mz * ez.y;
    cz[i] = base.z + mx * ex.z + my * ey.z + mz * ez.z;
    cw[i] = base.w + mx * ex.w + my * ey.w + mz * ez.w;
  }
  if (enc.ortho) {
    for (int i = 0; i < 8; ++i) d[i] = ortho_encoded_w(cz[i] / cw[i], enc.depth);
  } else {
    for (int i = 0; i < 8; ++i) d[i] = cw[i];
  }
  bool crosses = false;
  float nearest = std::numeric_limits<float>::infinity();
  float xmin = nearest, ymin = nearest, xmax = -nearest, ymax = -nearest;
  const float half_w = 0.5f * static_cast<float>(w), half_h = 0.5f * static_cast<float>(h);
  for (int i = 0; i < 8; ++i) {
    crosses |= !(cw[i] > 0.0f) || !(d[i] > near_w);
    nearest = std::min(nearest, d[i]);
    const float sx = (cx[i] / cw[i] + 1.0f) * half_w;
    const float sy = (1.0f - cy[i] / cw[i]) * half_h;
    xmin = std::min(xmin, sx), xmax = std::max(xmax, sx);
    ymin = std::min(ymin, sy), ymax = std::max(ymax, sy);
  }
  if (crosses) {
    r.crosses_near = true;
    return r;
  }
  r.nearest_w = nearest;
  if (!(xmax >= 0.0f && ymax >= 0.0f && xmin < static_cast<float>(w) && ymin < static_cast<float>(h))) {
    r.offscreen = true;
    return r;
  }
  r.area = (std::min(xmax, float(w)) - std::max(xmin, 0.0f)) *
           (std::min(ymax, float(h)) - std::max(ymin, 0.0f)) /
           (static_cast<float>(w) * static_cast<float>(h));
  // One pixel of margin absorbs rounding of the projected corners.
  r.x0 = std::clamp(static_cast<int>(std::floor(xmin)) - 1, 0, w - 1);
  r.x1 = std::clamp(static_cast<int>(std::floor(xmax)) + 1, 0, w - 1);
  r.y0 = std::clamp(static_cast<int>(std::floor(ymin)) - 1, 0, h - 1);
  r.y1 = std::clamp(static_cast<int>(std::floor(ymax)) + 1, 0, h - 1);
  return r;
}

// An occludee (or occluder candidate) carrying its rectangle, so boxes are projected once.
ContextImpl::Occludee occludee(float key, std::uint32_t unit, const ScreenRect& r) noexcept {
  return {key,
          unit,
          static_cast<std::uint16_t>(r.x0),
          static_cast<std::uint16_t>(r.y0),
          static_cast<std::uint16_t>(r.x1),
          static_cast<std::uint16_t>(r.y1),
          r.area};
}

struct OcclusionFrame {
  const CullerImpl& c;
  ContextImpl& ctx;
  StageFrame& f;
  float near_w;
  int w, h;
  std::uint64_t budget;
  DepthEncoding enc;
};

// Clip (x, y, 0, w') from an encoded orthographic vertex (x_ndc w', y_ndc w', w').
const glm::mat4 encoded_to_clip(glm::vec4(1, 0, 0, 0), glm::vec4(0, 1, 0, 0), glm::vec4(0, 0, 0, 1),
                                glm::vec4(0, 0, 0, 0));

inline glm::vec3 encode_vertex(const glm::mat4& m, const glm::vec3& p, DepthConvention depth) noexcept {
  const glm::vec4 c = m * glm::vec4(p, 1.0f);
  const float we = ortho_encoded_w(c.z / c.w, depth);
  if (!(we > 0.0f)) return {0.0f, 0.0f, -1.0f};  // rejected as "near" by the rasterizer
  return {c.x / c.w * we, c.y / c.w * we, we};
}

// Draws triangles `indices` of `positions` under clip = m * (p, 1), re-encoding the vertices
// for orthographic views (into the context's scratch, sized at make_context()).
void draw_depth(OcclusionFrame& of, const glm::mat4& m, std::span<const glm::vec3> positions,
                std::span<const std::uint32_t> indices) {
  if (!of.enc.ortho) {
    (void)draw_conservative_depth(m, positions, indices, of.w, of.h, of.ctx.depth, of.near_w);
    return;
  }
  std::vector<glm::vec3>& enc = of.ctx.ortho_positions;
  if (positions.size() <= enc.size()) {
    for (std::size_t i = 0; i < positions.size(); ++i) enc[i] = encode_vertex(m, positions[i], of.enc.depth);
    (void)draw_conservative_depth(encoded_to_clip, std::span<const glm::vec3>(enc.data(), positions.size()),
                                  indices, of.w, of.h, of.ctx.depth, of.near_w);
    return;
  }
  // A primitive larger than the scratch (not sized for it): encode per triangle instead.
  static constexpr std::uint32_t tri[3] = {0, 1, 2};
  glm::vec3 v[3];
  for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
    bool ok = true;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t i = indices[t + static_cast<std::size_t>(k)];
      if (i >= positions.size()) ok = false;
      if (ok) v[k] = encode_vertex(m, positions[i], of.enc.depth);
    }
    if (ok) {
      (void)draw_conservative_depth(encoded_to_clip, v, tri, of.w, of.h, of.ctx.depth, of.near_w);
    }
  }
}

void draw_object(OcclusionFrame& of, std::uint32_t o) {
  const Scene& scene = *of.c.scene;
  const NodeId node = of.c.units.node[o];
  const std::int32_t mi = scene.graph.mesh(node);
  const Mesh& mesh = scene.meshes[static_cast<std::size_t>(mi)];
  const glm::mat4 m = of.f.view->view_projection * scene.graph.world(node);
  for (const Primitive& p : mesh.primitives) {
    if (p.triangle_count() > of.budget) return;
    of.budget -= p.triangle_count();
    draw_depth(of, m, p.positions, p.indices);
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
  draw_depth(of, m, p.positions, std::span<const std::uint32_t>(u.local_indices.data() + i0, i1 - i0));
  of.f.stats->occluder_triangles += ci.triangle_count;
  ++of.f.stats->occluders_drawn;
  of.ctx.occluder_clusters.push_back(k);  // reserved for every cluster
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
  ctx.depth_view = {};
  ctx.occluder_objects.clear();
  ctx.occluder_clusters.clear();
  const OcclusionConfig& cfg = c.config.occlusion;
  const CullUnits& u = c.units;
  ViewScratch& vs = *f.scratch;
  const glm::mat4& vp = f.view->view_projection;
  // Clip w of the near plane: the near plane is w = n for a perspective matrix, and the plane's
  // distance at the eye is -n (unit normal along the view axis).
  // Orthographic: the near plane is w' = 1/4. Either way the margin keeps geometry grazing the
  // near plane out of the occluders and never culls a box touching it.
  const DepthEncoding enc{!f.perspective, f.view->depth};
  const float near_w =
      (enc.ortho ? ortho_near_w : std::max(-f.frustum.distance(frustum_near_plane, f.view->eye), 0.0f)) *
      (1.0f + 1e-5f);
  const int w = cfg.width, h = cfg.height;
  OcclusionFrame of{c, ctx, f, near_w, w, h, cfg.max_occluder_triangles, enc};
  clear_conservative_depth(ctx.depth);
  std::fill(ctx.drawn.begin(), ctx.drawn.end(), 0);

  // Occludees (front to back) and occluder candidates by projected area.
  ctx.occludees.clear();
  ctx.candidates.clear();
  for (std::uint32_t o : vs.survivors) {
    const std::uint32_t k0 = u.cluster_begin[o], k1 = u.cluster_begin[o + 1];
    const ScreenRect r = project_box(vp, u.aabb[o], near_w, w, h, enc);
    if (!r.crosses_near && !r.offscreen && r.area >= cfg.min_occluder_area) {
      ctx.candidates.push_back(occludee(-r.area, o, r));
    }
    if (k0 == k1) {
      if (!r.crosses_near && !r.offscreen) ctx.occludees.push_back(occludee(r.nearest_w, o, r));
      continue;
    }
    for (std::uint32_t k = k0; k < k1; ++k) {
      if (vs.cluster_reason[k] != CullReason::visible) continue;
      const ScreenRect rk = project_box(vp, u.clusters[k].aabb, near_w, w, h, enc);
      if (!rk.crosses_near && !rk.offscreen)
        ctx.occludees.push_back(occludee(rk.nearest_w, k | cluster_flag, rk));
    }
  }
  sort_front_to_back(ctx);
  // Initial occluders: designated, last frame's visible set, then the largest on screen.
  for (std::uint32_t o : cfg.designated_occluders) {
    if (!ctx.drawn[o]) draw_object(of, o), ctx.drawn[o] = 1;
  }
  if (cfg.use_previous_visible && vs.has_previous) {
    for (std::uint32_t o : vs.survivors) {
      if (vs.previous_visible[o] && !ctx.drawn[o]) draw_object(of, o), ctx.drawn[o] = 1;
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
    for (std::size_t i = 0; i < k_first; ++i) {
      const std::uint32_t o = ctx.candidates[i].unit;
      if (!ctx.drawn[o]) draw_object(of, o), ctx.drawn[o] = 1;
    }
  }
  ctx.hiz.build(ctx.depth, w, h);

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
      bool occluded = ctx.hiz.max_depth(r.x0, r.y0, r.x1, r.y1) * (1.0f + 1e-5f) < r.key;
      if (!occluded && cfg.fragment_threshold > 0) {
        // NON-CONSERVATIVE (opt-in): count pixels of the rectangle not proven hidden.
        std::uint32_t open = 0;
        const std::span<const float> d0 = ctx.hiz.level(0);
        for (int y = r.y0; y <= r.y1 && open < cfg.fragment_threshold; ++y) {
          for (int x = r.x0; x <= r.x1 && open < cfg.fragment_threshold; ++x) {
            open +=
                d0[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x)] *
                    (1.0f + 1e-5f) >=
                r.key;
          }
        }
        occluded = open < cfg.fragment_threshold;
      }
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
      if (cfg.visible_become_occluders && r.area >= cfg.min_occluder_area) {
        const std::uint32_t owner = is_cluster ? u.clusters[id].object : id;
        if (!ctx.drawn[owner]) ctx.occluders.push_back(unit);
      }
    }
    if (!ctx.occluders.empty() && of.budget > 0) {
      for (std::uint32_t unit : ctx.occluders) {
        if (unit & cluster_flag) {
          draw_cluster(of, unit & ~cluster_flag);
        } else {
          draw_object(of, unit);
          ctx.drawn[unit] = 1;
        }
      }
      ctx.occluders.clear();
      ctx.hiz.build(ctx.depth, w, h);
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
  ctx.depth_view = ctx.depth;
}

}  // namespace cullkit::detail
