// Portal stage: cells reached from the camera's cell through chains of portals, each with the
// narrowed frusta it is seen through; objects of a cell are kept when their box meets one of
// them.
//
// Conservativeness:
//  - start cells are all cells whose bounds, grown by the near-rectangle radius, contain the eye
//    (a camera in a doorway starts in both rooms); no start cell -> the stage keeps everything;
//  - a portal polygon is clipped (Sutherland-Hodgman, with the planes' slack) against the frustum
//    it is seen through; the narrowed frustum is bounded by the planes through the eye and each
//    clipped edge plus the view's near/far planes: every line of sight through the clipped
//    portal lies in it;
//  - when the eye is closer to a portal's plane than the near-rectangle radius (the near plane may
//    cross the portal), or the polygon is degenerate, the frustum is passed on unnarrowed;
//  - a cell already on the current chain is not re-entered (a straight line of sight cannot
//    leave and re-enter a convex cell); chains longer than max_depth or more than max_frusta
//    frusta make the stage keep everything this frame (portal_fallback); so do orthographic views.
#include <cullkit/scene/clip_polygon.hpp>

#include "culler_impl.hpp"

#include <algorithm>
#include <cmath>
#include <span>

namespace cullkit::detail {
namespace {

// Clips polygon `poly` against every plane of `ps` (cullkit::clip_convex_polygon, using `tmp`);
// returns false when the polygon would exceed the scratch capacity (caller then treats the
// portal as unclipped). Crossing points are interpolated along the polygon's edges
// (CutAlongEdge), as the narrowed frusta have always been built; a portal is one polygon, so the
// shared-edge agreement of CutFromFront buys nothing here.
// Only planes through (or behind) the eye clip: a line of sight crosses the portal between the
// eye and the visible point, so the near plane must not cut the portal (a portal closer than the
// near plane still lets the rays that start beyond it through).
bool clip_polygon(const PlaneSet& ps, const glm::vec3& eye, float eye_tol, std::vector<glm::vec3>& poly,
                  std::vector<glm::vec3>& tmp) {
  for (int i = 0; i < ps.count && poly.size() >= 3; ++i) {
    if (ps.distance(i, eye) < -eye_tol) continue;
    const float slack = ps.slack[static_cast<std::size_t>(i)];
    tmp.resize(tmp.capacity());  // reserved in make_context: never allocates
    const std::size_t m = clip_convex_polygon(
        std::span<const glm::vec3>(poly), std::span<glm::vec3>(tmp),
        [&](const glm::vec3& p) { return ps.distance(i, p) + slack; }, HalfSpace{}, CutAlongEdge{});
    if (m == clip_overflow) return false;
    tmp.resize(m);
    poly.swap(tmp);
  }
  return true;
}

float near_radius(const View& view) {
  const glm::mat4 inv = glm::inverse(view.view_projection);
  const float zn = view.depth == DepthConvention::standard ? -1.0f : 1.0f;
  float r = 0.0f;
  for (float x : {-1.0f, 1.0f}) {
    for (float y : {-1.0f, 1.0f}) {
      const glm::vec4 p = inv * glm::vec4(x, y, zn, 1.0f);
      if (std::fabs(p.w) > 0.0f) r = std::max(r, glm::length(glm::vec3(p) / p.w - view.eye));
    }
  }
  return std::isfinite(r) ? r * 1.01f + 1e-6f : std::numeric_limits<float>::infinity();
}

}  // namespace

void run_portal_stage(const CullerImpl& c, ContextImpl& ctx, StageFrame& f) {
  const PortalGraph& g = c.portals;
  const CullUnits& u = c.units;
  CullStats& st = *f.stats;
  if (!f.perspective) {
    // Narrowed frusta are cones from the eye through portal edges; parallel (orthographic) view
    // rays would need prisms instead. Until then orthographic views keep everything here.
    st.portal_fallback = true;
    return;
  }
  const std::size_t cells = g.cell_bounds.size();
  const glm::vec3 eye = f.view->eye;
  const float rn = near_radius(*f.view);
  std::fill(ctx.cell_head.begin(), ctx.cell_head.end(), no_index);
  std::fill(ctx.on_path.begin(), ctx.on_path.end(), 0);
  ctx.portal_frusta.clear();
  ctx.portal_stack.clear();
  const std::size_t max_frusta = static_cast<std::size_t>(c.config.portals.max_frusta);
  const auto max_depth = static_cast<std::uint32_t>(c.config.portals.max_depth);
  bool overflow = false;
  bool any_start = false;
  auto add_frustum = [&](std::uint32_t cell, const PlaneSet& ps) -> std::uint32_t {
    if (ctx.portal_frusta.size() >= max_frusta) {
      overflow = true;
      return no_index;
    }
    ctx.portal_frusta.push_back({ps, ctx.cell_head[cell]});
    const auto id = static_cast<std::uint32_t>(ctx.portal_frusta.size() - 1);
    ctx.cell_head[cell] = id;
    return id;
  };
  // Near and far planes of the view close every narrowed frustum.
  const glm::vec4 near_plane = f.frustum.planes[frustum_near_plane];
  const bool has_far = f.frustum.count > frustum_near_plane + 1;
  const glm::vec4 far_plane = has_far ? f.frustum.planes[frustum_near_plane + 1] : glm::vec4(0.0f);

  for (std::uint32_t start = 0; start < cells && !overflow; ++start) {
    const Aabb& b = g.cell_bounds[start];
    if (b.empty() || !(distance_squared(b, eye) <= rn * rn)) continue;
    any_start = true;
    const std::uint32_t f0 = add_frustum(start, f.frustum);
    if (f0 == no_index) break;
    ctx.portal_stack.push_back({start, f0, 0, g.cell_portal_begin[start]});
    ctx.on_path[start] = 1;
    while (!ctx.portal_stack.empty() && !overflow) {
      ContextImpl::PortalItem& it = ctx.portal_stack.back();
      if (it.link_cursor >= g.cell_portal_begin[it.cell + 1]) {
        ctx.on_path[it.cell] = 0;
        ctx.portal_stack.pop_back();
        continue;
      }
      const PortalGraph::Link link = g.links[it.link_cursor++];
      if (ctx.on_path[link.to]) continue;
      const PlaneSet& current = ctx.portal_frusta[it.frustum].planes;
      const std::uint32_t p0 = g.polygon_begin[link.portal], p1 = g.polygon_begin[link.portal + 1];
      const glm::vec4 pp = g.portal_plane[link.portal];
      const bool degenerate = (p1 - p0) < 3 || glm::length(glm::vec3(pp)) == 0.0f;
      PlaneSet narrowed;
      bool narrow = !degenerate && std::fabs(glm::dot(glm::vec3(pp), eye) + pp.w) > rn;
      if (!degenerate) {
        ctx.poly_a.assign(g.polygon_points.begin() + p0, g.polygon_points.begin() + p1);
        if (!clip_polygon(current, eye, 1e-3f * rn, ctx.poly_a, ctx.poly_b)) {
          narrow = false;
        } else if (ctx.poly_a.size() < 3) {
          continue;  // the portal is not seen through the current frustum
        }
      }
      if (narrow) {
        glm::vec3 centroid(0.0f);
        for (const glm::vec3& p : ctx.poly_a) centroid += p;
        centroid /= static_cast<float>(ctx.poly_a.size());
        (void)narrowed.add(near_plane);
        if (has_far) (void)narrowed.add(far_plane);
        const std::size_t k = ctx.poly_a.size();
        for (std::size_t e = 0; e < k; ++e) {
          const glm::vec3 a = ctx.poly_a[e] - eye, bb = ctx.poly_a[(e + 1) % k] - eye;
          glm::vec3 n = glm::cross(a, bb);
          const float len = glm::length(n);
          if (!(len > 1e-12f * glm::dot(a, a))) continue;  // eye on the edge line: drop the plane
          n /= len;
          if (glm::dot(n, centroid - eye) < 0.0f) n = -n;
          (void)narrowed.add(glm::vec4(n, -glm::dot(n, eye)));  // dropping a plane only widens
        }
      }
      if (it.depth + 1 > max_depth) {
        overflow = true;
        break;
      }
      const std::uint32_t nf = add_frustum(link.to, narrow ? narrowed : current);
      if (nf == no_index) break;
      ++st.portal_frusta;
      const std::uint32_t depth = it.depth + 1;
      ctx.portal_stack.push_back({link.to, nf, depth, g.cell_portal_begin[link.to]});
      ctx.on_path[link.to] = 1;
    }
    while (!ctx.portal_stack.empty()) {
      ctx.on_path[ctx.portal_stack.back().cell] = 0;
      ctx.portal_stack.pop_back();
    }
  }
  for (std::size_t cell = 0; cell < cells; ++cell) st.portal_cells_visited += ctx.cell_head[cell] != no_index;
  if (!any_start || overflow) {
    st.portal_fallback = true;
    return;
  }
  StageCounters& sc = st.portal;
  ViewScratch& vs = *f.scratch;
  auto seen = [&](std::uint32_t cell, const Aabb& box) {
    for (std::uint32_t fi = ctx.cell_head[cell]; fi != no_index; fi = ctx.portal_frusta[fi].next) {
      if (classify(ctx.portal_frusta[fi].planes, box) != Containment::outside) return true;
    }
    return false;
  };
  auto seen_any = [&](std::uint32_t o, const Aabb& box) {
    for (std::uint32_t t = u.touch_begin[o]; t < u.touch_begin[o + 1]; ++t) {
      if (seen(u.touch_cells[t], box)) return true;
    }
    return false;
  };
  sc.objects_culled += compact_survivors(vs, [&](std::uint32_t o, bool) {
    const std::uint32_t cell = u.cell[o];
    if (cell == no_index) return true;
    if (!seen_any(o, u.aabb[o])) {
      cull_object(c, f, o, CullReason::portal);
      const std::uint32_t k0 = u.cluster_begin[o], k1 = u.cluster_begin[o + 1];
      sc.triangles_culled += u.triangles[o];
      sc.clusters_culled += k1 - k0;
      return false;
    }
    const std::uint32_t k0 = u.cluster_begin[o], k1 = u.cluster_begin[o + 1];
    if (k0 == k1) return true;
    std::size_t alive = 0;
    for (std::uint32_t k = k0; k < k1; ++k) {
      if (vs.cluster_reason[k] != CullReason::visible) continue;
      if (seen_any(o, u.clusters[k].aabb)) {
        ++alive;
      } else {
        vs.cluster_reason[k] = CullReason::portal;
        ++sc.clusters_culled;
        sc.triangles_culled += u.clusters[k].triangle_count;
      }
    }
    if (alive == 0) {
      f.objects[o] = CullReason::portal;
      return false;
    }
    return true;
  });
}

}  // namespace cullkit::detail
