// The Culler's per-frame driver: cull_views() checks the call, sets up one frame per view, runs
// the frustum stage for all views at once, then per view the portal, backface and occlusion
// stages, and writes the totals. Also the names of the enums and the accessors. The stages live in
// frustum_stage.cpp, portal_stage.cpp, backface_stage.cpp and occlusion_stage.cpp; the build and
// context sizing in culler_build.cpp; inspection in culler_inspect.cpp.
#include "culler_impl.hpp"
#include "spatial_structures.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <span>

namespace cullkit {
namespace detail {
namespace {

bool is_perspective(const glm::mat4& m) noexcept {
  // Row 3 of P * V is (0, 0, 0, 1) for an affine (orthographic) projection.
  return std::fabs(m[0][3]) + std::fabs(m[1][3]) + std::fabs(m[2][3]) > 0.0f;
}

// The status of a call whose arguments the culler cannot use (views, buffers, context), or ok.
CullStatus check_call(const CullerImpl& c, const ContextImpl& ctx, std::span<const View> views,
                      std::span<const CullOutputs> outputs, std::span<const CullStats> stats) noexcept {
  if (ctx.generation != c.generation) return CullStatus::context_mismatch;
  if (c.revision && c.revision->load(std::memory_order_relaxed) != c.built_revision) {
    return CullStatus::scene_changed;
  }
  if (c.dyn.pending) return CullStatus::update_pending;
  if (views.size() > static_cast<std::size_t>(Culler::max_views)) return CullStatus::too_many_views;
  if (outputs.size() != views.size() || (!stats.empty() && stats.size() != views.size())) {
    return CullStatus::output_too_small;
  }
  const std::size_t n = c.units.node.size(), nk = c.units.clusters.size();
  for (std::size_t v = 0; v < views.size(); ++v) {
    if (!is_valid(views[v])) return CullStatus::invalid_view;
    if (outputs[v].objects.size() < n || (!outputs[v].clusters.empty() && outputs[v].clusters.size() < nk) ||
        (!outputs[v].visible_ids.empty() && outputs[v].visible_ids.size() < n)) {
      return CullStatus::output_too_small;
    }
  }
  return CullStatus::ok;
}

// Sets up the frame of one view: planes, zeroed stats, empty survivor lists, and every object and
// cluster marked culled by the frustum (visible when the frustum stage is off). False when the
// matrix yields no frustum.
bool begin_frame(const CullerImpl& c, const View& view, CullReason* objects, ViewScratch& scratch,
                 CullStats& stats, StageFrame& f) {
  f.view = &view;
  bool ok = true;
  f.frustum = frustum_from_matrix(view.view_projection, view.depth, &ok);
  if (!ok) return false;
  f.perspective = is_perspective(view.view_projection);
  f.scratch = &scratch;
  f.objects = objects;
  f.stats = &stats;
  stats = CullStats{};
  scratch.survivors.clear();
  scratch.survivor_inside.clear();
  const CullReason initial =
      has_stage(c.config.stages, CullStage::frustum) ? CullReason::frustum : CullReason::visible;
  std::fill_n(objects, c.units.node.size(), initial);
  std::fill(scratch.cluster_reason.begin(), scratch.cluster_reason.end(), initial);
  return true;
}

// Without the frustum stage every object survives with all its clusters (already visible).
void keep_every_object(const CullerImpl& c, StageFrame& f) {
  const std::uint32_t n = static_cast<std::uint32_t>(c.units.node.size());
  for (std::uint32_t o = 0; o < n; ++o) {
    f.scratch->survivors.push_back(o);
    f.scratch->survivor_inside.push_back(0);
  }
}

// Adds the survivors, their triangles and their still-visible clusters to a stage's input counters.
void count_stage_input(const CullerImpl& c, const ViewScratch& vs, StageCounters& sc) {
  const CullUnits& u = c.units;
  sc.objects_tested += vs.survivors.size();
  for (std::uint32_t o : vs.survivors) {
    const std::uint32_t k0 = u.cluster_begin[o], k1 = u.cluster_begin[o + 1];
    if (k0 == k1) {
      sc.triangles_tested += u.triangles[o];
      continue;
    }
    for (std::uint32_t k = k0; k < k1; ++k) {
      if (vs.cluster_reason[k] != CullReason::visible) continue;
      ++sc.clusters_tested;
      sc.triangles_tested += u.clusters[k].triangle_count;
    }
  }
}

// Runs `stage` and records its wall time in `sc`.
template <class Stage>
void run_timed(StageCounters& sc, Stage&& stage) {
  const auto t0 = Clock::now();
  stage();
  sc.ms = ms_since(t0);
}

// Objects, clusters and triangles left visible after the last stage.
void count_visible(const CullerImpl& c, StageFrame& f) {
  const CullUnits& u = c.units;
  CullStats& st = *f.stats;
  st.objects_visible = f.scratch->survivors.size();
  // Without clusters, when no stage after the frustum removed anything, the frustum's kept
  // triangles are the total (saves a pass over every survivor).
  if (has_stage(c.config.stages, CullStage::frustum) && u.clusters.empty() &&
      st.objects_visible == st.frustum.objects_kept()) {
    st.triangles_visible = st.frustum.triangles_kept();
    return;
  }
  for (std::uint32_t o : f.scratch->survivors) {
    const std::uint32_t k0 = u.cluster_begin[o], k1 = u.cluster_begin[o + 1];
    if (k0 == k1) {
      st.triangles_visible += u.triangles[o];
      continue;
    }
    for (std::uint32_t k = k0; k < k1; ++k) {
      if (f.scratch->cluster_reason[k] == CullReason::visible) {
        ++st.clusters_visible;
        st.triangles_visible += u.clusters[k].triangle_count;
      }
    }
  }
}

// Keeps this frame's visible set for the next frame's occluders.
void remember_visible(ViewScratch& vs) {
  std::fill(vs.previous_visible.begin(), vs.previous_visible.end(), 0);
  for (std::uint32_t o : vs.survivors) vs.previous_visible[o] = 1;
  vs.has_previous = true;
}

}  // namespace
}  // namespace detail

using detail::ContextImpl;
using detail::CullerImpl;

const char* to_string(CullStatus s) noexcept {
  switch (s) {
    case CullStatus::ok:
      return "ok";
    case CullStatus::invalid_view:
      return "invalid view (non-finite matrix or eye, or empty viewport)";
    case CullStatus::output_too_small:
      return "output buffer shorter than the object or cluster count";
    case CullStatus::context_mismatch:
      return "context was made by another culler or an older build";
    case CullStatus::too_many_views:
      return "more views than Culler::max_views";
    case CullStatus::scene_changed:
      return "the scene graph gained nodes or mesh bounds after the culler was built";
    case CullStatus::update_pending:
      return "objects were moved, added or removed since the last Culler::update()";
  }
  return "unknown";
}

const char* to_string(CullReason r) noexcept {
  switch (r) {
    case CullReason::visible:
      return "visible";
    case CullReason::frustum:
      return "frustum";
    case CullReason::portal:
      return "portal";
    case CullReason::backface:
      return "backface";
    case CullReason::occlusion:
      return "occlusion";
  }
  return "unknown";
}

const char* to_string(CullStructure s) noexcept {
  switch (s) {
    case CullStructure::flat:
      return "flat";
    case CullStructure::graph:
      return "graph";
    case CullStructure::octree:
      return "octree";
    case CullStructure::quadtree:
      return "quadtree";
    case CullStructure::kdtree:
      return "kdtree";
    case CullStructure::bsp:
      return "bsp";
    case CullStructure::bvh:
      return "bvh";
  }
  return "unknown";
}

bool parse_structure(const char* name, CullStructure& out) noexcept {
  if (name == nullptr) return false;
  for (auto s : {CullStructure::flat, CullStructure::graph, CullStructure::octree, CullStructure::quadtree,
                 CullStructure::kdtree, CullStructure::bsp, CullStructure::bvh}) {
    if (std::strcmp(name, to_string(s)) == 0) {
      out = s;
      return true;
    }
  }
  return false;
}

CullContext::CullContext() : impl_(std::make_unique<Impl>()) {}
CullContext::CullContext(CullContext&&) noexcept = default;
CullContext& CullContext::operator=(CullContext&&) noexcept = default;
CullContext::~CullContext() = default;

std::span<const float> CullContext::occlusion_depth() const noexcept {
  if (!impl_->occlusion_ran || !impl_->occlusion.read_depth(impl_->depth_readback)) return {};
  return impl_->depth_readback;
}
std::span<const std::uint32_t> CullContext::occluder_objects() const noexcept {
  return impl_->occluder_objects;
}
std::span<const std::uint32_t> CullContext::occluder_clusters() const noexcept {
  return impl_->occluder_clusters;
}

Culler::Culler(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Culler::Culler(Culler&&) noexcept = default;
Culler& Culler::operator=(Culler&&) noexcept = default;
Culler::~Culler() = default;

CullStatus Culler::cull(const View& view, CullContext& context, const CullOutputs& outputs,
                        CullStats* stats) const {
  CullStats local;
  return cull_views(std::span<const View>(&view, 1), context, std::span<const CullOutputs>(&outputs, 1),
                    std::span<CullStats>(stats != nullptr ? stats : &local, 1));
}

CullStatus Culler::cull_views(std::span<const View> views, CullContext& context,
                              std::span<const CullOutputs> outputs, std::span<CullStats> stats) const {
  const auto t_start = detail::Clock::now();
  const CullerImpl& s = *impl_;
  ContextImpl& ctx = *context.impl_;
  // A context of this culler made before adds or a rebuild grows now (allocates once).
  if (ctx.generation == s.generation && ctx.layout != s.dyn.layout) detail::size_context(s, ctx);
  if (const CullStatus status = detail::check_call(s, ctx, views, outputs, stats); status != CullStatus::ok) {
    return status;
  }
  ctx.occlusion_ran = false;
  CullStats unreported_stats[max_views];
  detail::StageFrame frame_storage[max_views];
  const std::span<detail::StageFrame> frames(frame_storage, views.size());
  for (std::size_t v = 0; v < views.size(); ++v) {
    CullStats& st = stats.empty() ? unreported_stats[v] : stats[v];
    if (!detail::begin_frame(s, views[v], outputs[v].objects.data(), ctx.views[v], st, frames[v])) {
      return CullStatus::invalid_view;
    }
  }

  if (has_stage(s.config.stages, CullStage::frustum)) {
    detail::run_frustum_stage(s, ctx, frames);
  } else {
    for (detail::StageFrame& f : frames) detail::keep_every_object(s, f);
  }

  for (std::size_t v = 0; v < views.size(); ++v) {
    detail::StageFrame& f = frames[v];
    CullStats& st = *f.stats;
    if (has_stage(s.config.stages, CullStage::portal) && !s.portals.cell_bounds.empty()) {
      detail::run_timed(st.portal, [&] {
        detail::count_stage_input(s, *f.scratch, st.portal);
        detail::run_portal_stage(s, ctx, f);
      });
    }
    if (has_stage(s.config.stages, CullStage::backface)) {
      detail::run_timed(st.backface, [&] { detail::run_backface_stage(s, ctx, f); });
    }
    if (has_stage(s.config.stages, CullStage::occlusion)) {
      detail::run_timed(st.occlusion, [&] {
        detail::count_stage_input(s, *f.scratch, st.occlusion);
        detail::run_occlusion_stage(s, ctx, f);
      });
    }
    detail::count_visible(s, f);
    if (!outputs[v].clusters.empty()) {
      std::copy(f.scratch->cluster_reason.begin(), f.scratch->cluster_reason.end(),
                outputs[v].clusters.begin());
    }
    // The survivors are exactly the visible objects (every stage compacts what it culls).
    if (!outputs[v].visible_ids.empty()) {
      std::copy(f.scratch->survivors.begin(), f.scratch->survivors.end(), outputs[v].visible_ids.begin());
    }
    if (outputs[v].visible_count != nullptr) *outputs[v].visible_count = f.scratch->survivors.size();
    if (s.config.occlusion.use_previous_visible) detail::remember_visible(*f.scratch);
  }
  const double total = detail::ms_since(t_start);
  for (const detail::StageFrame& f : frames) f.stats->total_ms = total;
  return CullStatus::ok;
}

const CullerConfig& Culler::config() const noexcept {
  return impl_->config;
}
std::size_t Culler::object_count() const noexcept {
  return impl_->units.node.size();
}
std::size_t Culler::cluster_count() const noexcept {
  return impl_->units.clusters.size();
}
NodeId Culler::object_node(std::uint32_t o) const noexcept {
  return impl_->units.node[o];
}
std::uint32_t Culler::object_of_node(NodeId node) const noexcept {
  return node < impl_->units.object_of_node.size() ? impl_->units.object_of_node[node] : detail::no_index;
}
std::uint32_t Culler::object_triangles(std::uint32_t o) const noexcept {
  return impl_->units.triangles[o];
}
const Aabb& Culler::object_bounds(std::uint32_t o) const noexcept {
  return impl_->units.aabb[o];
}
std::pair<std::uint32_t, std::uint32_t> Culler::object_clusters(std::uint32_t o) const noexcept {
  return {impl_->units.cluster_begin[o], impl_->units.cluster_begin[o + 1] - impl_->units.cluster_begin[o]};
}
const ClusterInfo& Culler::cluster(std::uint32_t k) const noexcept {
  return impl_->units.clusters[k];
}
std::uint32_t Culler::cluster_of_triangle(std::uint32_t object, std::uint32_t primitive,
                                          std::uint32_t local_triangle) const noexcept {
  const detail::CullUnits& u = impl_->units;
  if (object >= u.node.size()) return detail::no_index;
  const std::int32_t mesh = u.object_mesh[object];
  if (mesh < 0) return detail::no_index;
  const std::uint32_t p0 = u.mesh_prim_begin[static_cast<std::size_t>(mesh)];
  const std::uint32_t p1 = u.mesh_prim_begin[static_cast<std::size_t>(mesh) + 1];
  if (p0 + primitive >= p1) return detail::no_index;
  const std::uint32_t off = u.prim_tri_begin[p0 + primitive];
  if (off == detail::no_index) return detail::no_index;
  if (local_triangle >= u.prim_triangles[p0 + primitive]) return detail::no_index;
  return u.cluster_begin[object] + u.tri_cluster[off + local_triangle];
}
std::uint32_t Culler::object_cell(std::uint32_t o) const noexcept {
  return impl_->units.cell[o];
}
double Culler::build_ms() const noexcept {
  return impl_->build_ms;
}

}  // namespace cullkit
