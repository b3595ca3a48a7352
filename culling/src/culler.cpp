// The Culler: build (units, hierarchy, portal graph, spatial structure) and the per-frame
// pipeline frustum -> portal -> backface -> occlusion.
#include "culler_impl.hpp"
#include "frustum_visitor.hpp"

#include <cullkit/culling/depth_sort.hpp>

#include <cullkit/spatial/bsp.hpp>
#include <cullkit/spatial/bvh.hpp>
#include <cullkit/spatial/kd_tree.hpp>
#include <cullkit/spatial/loose_octree.hpp>
#include <cullkit/spatial/loose_quadtree.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <span>
#include <stdexcept>
#include <string>
#include <variant>

namespace cullkit {
namespace detail {

// The spatial index the frustum stage traverses (monostate: flat, graph or an empty scene). Every
// alternative offers frustum(visitor, QueryScratch&) over object AABBs (primitive id = object
// index), with plane masks handed down and fully-inside subtrees emitted without tests. Node
// bounds always contain the full boxes of the objects below them (KD-tree/BSP content boxes are
// unions of unclipped object boxes; loose boxes contain their objects), so a subtree rejected for
// a view holds nothing that view can see: the result is conservative, and each object is emitted
// at most once (KD-tree/BSP references are de-duplicated by the context's QueryScratch).
struct SpatialStructures {
  std::variant<std::monostate, Bvh, LooseOctree, LooseQuadtree, KdTree, Bsp> index;
  // KD-tree/BSP only: objects too large for the index (box diagonal > 1/4 of the scene's), tested
  // directly each frame. One such object (a ground plane) is referenced by nearly every leaf and
  // would make every node's content box span the scene, so no subtree could ever be rejected.
  std::vector<std::uint32_t> overflow;
  // BVH only: the single-view fast path's layout (frustum_bvh.cpp).
  FlatBvh flat_bvh;
};

namespace {

// Builds the index of `structure` over the objects' boxes (leaf = objects per leaf).
void build_spatial_index(CullStructure structure, std::span<const BoxPrimitive> prims, std::uint32_t leaf,
                         SpatialStructures& out) {
  switch (structure) {
    case CullStructure::octree:
    case CullStructure::quadtree: {
      // Lazy subdivision at `leaf` objects per cell; the world is the objects' bounds.
      LooseTreeConfig lc;
      lc.leaf_capacity = leaf;
      if (structure == CullStructure::octree) {
        out.index = LooseOctree::build(prims, lc);
      } else {
        out.index = LooseQuadtree::build(prims, lc);
      }
      break;
    }
    case CullStructure::kdtree: {
      KdTreeConfig kc;
      kc.max_leaf_size = leaf;
      out.index = KdTree::build(prims, kc);
      break;
    }
    case CullStructure::bsp: {
      BspConfig bc;
      bc.max_leaf_size = leaf;
      out.index = Bsp::build(prims, bc);
      break;
    }
    default: {
      BvhConfig bc;
      bc.max_leaf_size = leaf;
      out.index = Bvh::build(prims, bc);
      break;
    }
  }
}

bool is_perspective(const glm::mat4& m) noexcept {
  // Row 3 of P * V is (0, 0, 0, 1) for an affine (orthographic) projection.
  return std::fabs(m[0][3]) + std::fabs(m[1][3]) + std::fabs(m[2][3]) > 0.0f;
}

void frustum_graph(const CullerImpl& c, MultiViewVisitor& vis, std::uint32_t* level_mask) {
  const GraphHierarchy& h = c.graph;
  const std::uint32_t n = static_cast<std::uint32_t>(h.skip.size());
  const GraphVolume vol = c.config.graph_volume;
  std::uint32_t pos = 0;
  while (pos < n) {
    const std::uint32_t d = h.depth[pos];
    const PlaneMask m = d == 0 ? all_planes : level_mask[d - 1];
    NodeClassification nc;
    if (vol == GraphVolume::sphere) {
      nc = vis.classify_node(pos, h.sub_sphere[pos], m);
    } else if (vol == GraphVolume::obb) {
      nc = vis.classify_node(pos, h.sub_obb[pos], m);
    } else {
      nc = vis.classify_node(pos, h.sub_aabb[pos], m);
    }
    if (nc.containment == Containment::outside) {
      pos = h.skip[pos];
      continue;
    }
    if (nc.containment == Containment::inside) {
      for (std::uint32_t i = h.object_begin[pos]; i < h.object_begin[h.skip[pos]]; ++i) {
        vis.emit(h.preorder_objects[i], Containment::inside);
      }
      pos = h.skip[pos];
      continue;
    }
    const std::uint32_t obj = h.object[pos];
    if (obj != no_index) {
      NodeClassification pc;
      if (vol == GraphVolume::sphere) {
        pc = vis.classify_primitive(obj, h.own_sphere[pos], nc.child_mask);
      } else if (vol == GraphVolume::obb) {
        pc = vis.classify_primitive(obj, h.own_obb[pos], nc.child_mask);
      } else {
        pc = vis.classify_primitive(obj, h.own_aabb[pos], nc.child_mask);
      }
      if (pc.containment != Containment::outside) vis.emit(obj, pc.containment);
    }
    level_mask[d] = nc.child_mask;
    ++pos;
  }
}

void frustum_flat(const CullerImpl& c, ContextImpl& ctx, MultiViewVisitor& vis) {
  const CullUnits& u = c.units;
  const std::size_t n = u.node.size();
  for (int v = 0; v < vis.views; ++v) {
    classify_aabbs(*vis.planes[v], u.object_soa(), std::span<Containment>(ctx.containment.data(), n),
                   c.config.simd);
    ViewScratch& vs = *vis.scratch[v];
    CullReason* out = vis.out[v];
    for (std::size_t i = 0; i < n; ++i) {
      const Containment k = ctx.containment[i];
      if (k == Containment::outside) continue;
      out[i] = CullReason::visible;
      vs.survivors.push_back(static_cast<std::uint32_t>(i));
      vs.survivor_inside.push_back(k == Containment::inside ? 1 : 0);
    }
  }
}

// Cluster-level frustum test for survivors that straddle the frustum.
void frustum_clusters(const CullerImpl& c, ContextImpl& ctx, StageFrame& f) {
  const CullUnits& u = c.units;
  ViewScratch& vs = *f.scratch;
  StageCounters& sc = f.stats->frustum;
  const std::size_t removed = compact_survivors(vs, [&](std::uint32_t o, bool inside) {
    const std::uint32_t k0 = u.cluster_begin[o], k1 = u.cluster_begin[o + 1];
    for (std::uint32_t k = k0; k < k1; ++k) vs.cluster_reason[k] = CullReason::visible;
    if (inside || k0 == k1) return true;
    const std::size_t nk = k1 - k0;
    for (std::size_t i = 0; i < nk; ++i) ctx.ids[i] = k0 + static_cast<std::uint32_t>(i);
    classify_aabbs_indexed(f.frustum, u.cluster_soa(), std::span<const std::uint32_t>(ctx.ids.data(), nk),
                           std::span<Containment>(ctx.containment.data(), nk), c.config.simd);
    std::size_t alive = 0;
    for (std::size_t i = 0; i < nk; ++i) {
      if (ctx.containment[i] == Containment::outside) {
        vs.cluster_reason[k0 + i] = CullReason::frustum;
        ++sc.clusters_culled;
        sc.triangles_culled += u.clusters[k0 + i].triangle_count;
      } else {
        ++alive;
      }
    }
    if (alive == 0) {
      f.objects[o] = CullReason::frustum;
      return false;
    }
    return true;
  });
  sc.objects_culled += removed;
}

// Normal-cone test (meshoptimizer): every triangle of the cluster faces away from `eye` when
// dot(normalize(apex - eye), axis) >= cutoff. A margin absorbs rounding.
bool cluster_backfacing(const ClusterInfo& k, const glm::vec3& eye) noexcept {
  if (!k.backface_safe || !(k.cone_cutoff < 0.999f)) return false;
  const glm::vec3 d = k.cone_apex - eye;
  const float len = glm::length(d);
  if (!(len > 0.0f)) return false;
  return glm::dot(d, k.cone_axis) >= (k.cone_cutoff + 1e-3f) * len;
}

// Orthographic form (meshoptimizer): with parallel view rays along unit `dir`, every triangle
// faces away when dot(dir, axis) >= cutoff (same margin).
bool cluster_backfacing_ortho(const ClusterInfo& k, const glm::vec3& dir) noexcept {
  if (!k.backface_safe || !(k.cone_cutoff < 0.999f)) return false;
  return glm::dot(dir, k.cone_axis) >= k.cone_cutoff + 1e-3f;
}

void backface_stage(const CullerImpl& c, StageFrame& f) {
  const CullUnits& u = c.units;
  ViewScratch& vs = *f.scratch;
  StageCounters& sc = f.stats->backface;
  const glm::vec4 near = f.frustum.planes[frustum_near_plane];
  // Orthographic views: every view ray runs along the near plane's inward normal.
  const glm::vec3 view_dir(near);
  PlaneSet near_only;
  (void)near_only.add(near);
  const std::size_t removed = compact_survivors(vs, [&](std::uint32_t o, bool) {
    const std::uint32_t k0 = u.cluster_begin[o], k1 = u.cluster_begin[o + 1];
    if (k0 == k1) return true;
    // A closed mesh hides its back faces only from outside: the object must lie entirely in front
    // of the near plane (so neither the eye nor the near-plane cut is inside it).
    if (classify(near_only, u.aabb[o]) != Containment::inside) return true;
    std::size_t alive = 0;
    for (std::uint32_t k = k0; k < k1; ++k) {
      if (vs.cluster_reason[k] != CullReason::visible) continue;
      ++sc.clusters_tested;
      sc.triangles_tested += u.clusters[k].triangle_count;
      const bool away = f.perspective ? cluster_backfacing(u.clusters[k], f.view->eye)
                                      : cluster_backfacing_ortho(u.clusters[k], view_dir);
      if (away) {
        vs.cluster_reason[k] = CullReason::backface;
        ++sc.clusters_culled;
        sc.triangles_culled += u.clusters[k].triangle_count;
      } else {
        ++alive;
      }
    }
    if (alive == 0) {
      f.objects[o] = CullReason::backface;
      return false;
    }
    return true;
  });
  sc.objects_culled += removed;
}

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

}  // namespace
}  // namespace detail

using detail::ContextImpl;
using detail::CullerImpl;

struct Culler::Impl : detail::CullerImpl {};
struct CullContext::Impl : detail::ContextImpl {};

const char* to_string(CullStatus s) noexcept {
  switch (s) {
    case CullStatus::ok:
      return "ok";
    case CullStatus::invalid_view:
      return "invalid view (non-finite matrix or eye, or empty viewport)";
    case CullStatus::output_too_small:
      return "output buffer shorter than the object or cluster count";
    case CullStatus::context_mismatch:
      return "context was made by another culler";
    case CullStatus::too_many_views:
      return "more views than Culler::max_views";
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

std::size_t CullContext::capacity_bytes() const noexcept {
  const ContextImpl& c = *impl_;
  std::size_t b = c.containment.capacity() + c.ids.capacity() * 4 + c.cluster_alive.capacity() * 4 +
                  c.portal_frusta.capacity() * sizeof(detail::PortalFrustum) + c.cell_head.capacity() * 4 +
                  c.on_path.capacity() + c.portal_stack.capacity() * sizeof(ContextImpl::PortalItem) +
                  (c.poly_a.capacity() + c.poly_b.capacity()) * sizeof(glm::vec3) + c.depth.capacity() * 4 +
                  c.hiz.capacity_bytes() +
                  (c.occludees.capacity() + c.candidates.capacity() + c.occludee_sort_buffer.capacity()) *
                      sizeof(ContextImpl::Occludee) +
                  c.occludee_buckets.capacity() * 4 + c.occluders.capacity() * 4 + c.drawn.capacity() +
                  c.level_mask.capacity() * 4 + c.ortho_positions.capacity() * sizeof(glm::vec3) +
                  (c.occluder_objects.capacity() + c.occluder_clusters.capacity()) * 4;
  for (const auto& v : c.views) {
    b += v.survivors.capacity() * 4 + v.survivor_inside.capacity() + v.node_hints.capacity() +
         v.object_hints.capacity() + v.cluster_reason.capacity() + v.previous_visible.capacity();
  }
  return b;
}

std::span<const float> CullContext::occlusion_depth() const noexcept {
  return impl_->depth_view;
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

Culler Culler::build(const Scene& scene, const CullerConfig& config) {
  const auto t0 = detail::Clock::now();
  auto impl = std::make_unique<Impl>();
  impl->scene = &scene;
  impl->config = config;
  const OcclusionConfig& oc = config.occlusion;
  if (oc.width < 16 || oc.width > 4096 || oc.height < 16 || oc.height > 4096) {
    throw std::invalid_argument("OcclusionConfig size must be within [16, 4096] per axis (got " +
                                std::to_string(oc.width) + "x" + std::to_string(oc.height) + ")");
  }
  if (oc.batch_size == 0) throw std::invalid_argument("OcclusionConfig::batch_size must be > 0");
  if (config.portals.max_depth < 1 || config.portals.max_frusta < 1) {
    throw std::invalid_argument("PortalConfig limits must be >= 1");
  }
  if (scene.graph.size() > 0xfffffff0u)
    throw std::invalid_argument("scene has too many nodes for 32-bit ids");
  detail::build_units(scene, config.clusters, impl->units);
  for (std::uint32_t id : oc.designated_occluders) {
    if (id >= impl->units.node.size()) {
      throw std::invalid_argument(
          "designated occluder " + std::to_string(id) +
          " is not an object index (objects: " + std::to_string(impl->units.node.size()) + ")");
    }
  }
  detail::assign_cells(scene, impl->units);
  for (const std::uint32_t t : impl->units.triangles) impl->total_triangles += t;
  detail::build_portal_graph(scene, impl->portals);
  impl->spatial = std::make_unique<detail::SpatialStructures>();
  switch (config.structure) {
    case CullStructure::flat:
      impl->structure_nodes = 0;
      break;
    case CullStructure::graph:
      detail::build_graph_hierarchy(scene, impl->units, impl->graph);
      impl->structure_nodes = impl->graph.skip.size();
      break;
    case CullStructure::octree:
    case CullStructure::quadtree:
    case CullStructure::kdtree:
    case CullStructure::bsp:
    case CullStructure::bvh: {
      // Objects with empty bounds (no triangles) are never visible and stay out of the index.
      std::vector<BoxPrimitive> prims;
      prims.reserve(impl->units.node.size());
      for (std::uint32_t o = 0; o < impl->units.node.size(); ++o) {
        if (!impl->units.aabb[o].empty()) prims.push_back({o, impl->units.aabb[o]});
      }
      if ((config.structure == CullStructure::kdtree || config.structure == CullStructure::bsp) &&
          prims.size() > 1) {
        Aabb all;
        for (const BoxPrimitive& p : prims) all.expand(p.bounds);
        const float limit = 0.25f * glm::length(all.max - all.min);
        std::vector<BoxPrimitive> kept;
        kept.reserve(prims.size());
        for (const BoxPrimitive& p : prims) {
          if (glm::length(p.bounds.max - p.bounds.min) > limit) {
            impl->spatial->overflow.push_back(p.id);
          } else {
            kept.push_back(p);
          }
        }
        prims = std::move(kept);
      }
      if (prims.empty()) break;  // an empty scene keeps the empty variant: nothing to traverse
      const std::uint32_t leaf = std::max<std::uint32_t>(1, config.leaf_size);
      try {
        detail::build_spatial_index(config.structure, prims, leaf, *impl->spatial);
      } catch (const SpatialBuildError& e) {
        throw std::invalid_argument(std::string("building the ") + to_string(config.structure) +
                                    " for culling failed: " + e.what());
      }
      if (const Bvh* bvh = std::get_if<Bvh>(&impl->spatial->index)) {
        impl->spatial->flat_bvh.build(*bvh, impl->units.triangles);
      }
      impl->structure_nodes = std::visit(
          [](const auto& index) -> std::size_t {
            if constexpr (std::is_same_v<std::decay_t<decltype(index)>, std::monostate>) {
              return 0;
            } else {
              return index.stats().nodes;
            }
          },
          impl->spatial->index);
      break;
    }
    default:
      throw std::invalid_argument(std::string("structure '") + to_string(config.structure) +
                                  "' is not available in this build");
  }
  impl->build_ms = detail::ms_since(t0);
  return Culler(std::move(impl));
}

CullContext Culler::make_context() const {
  CullContext ctx;
  ContextImpl& c = *ctx.impl_;
  const CullerImpl& s = *impl_;
  c.owner = &s;
  const std::size_t n = s.units.node.size(), k = s.units.clusters.size();
  std::size_t max_clusters_per_object = 0;
  for (std::size_t o = 0; o < n; ++o) {
    max_clusters_per_object = std::max<std::size_t>(max_clusters_per_object,
                                                    s.units.cluster_begin[o + 1] - s.units.cluster_begin[o]);
  }
  c.containment.resize(std::max(n, max_clusters_per_object));
  c.ids.resize(std::max(n, max_clusters_per_object));
  c.level_mask.resize(s.graph.max_depth + 2);
  for (auto& v : c.views) {
    v.survivors.reserve(n);
    v.survivor_inside.reserve(n);
    v.node_hints.assign(s.structure_nodes, 0);
    v.object_hints.assign(n, 0);
    v.cluster_reason.assign(k, CullReason::visible);
    v.previous_visible.assign(n, 0);
  }
  const std::size_t cells = s.portals.cell_bounds.size();
  c.portal_frusta.reserve(static_cast<std::size_t>(s.config.portals.max_frusta));
  c.cell_head.assign(cells, detail::no_index);
  c.on_path.assign(cells, 0);
  c.portal_stack.reserve(static_cast<std::size_t>(s.config.portals.max_depth) + 2);
  c.poly_a.reserve(64);
  c.poly_b.reserve(64);
  const std::size_t pixels = static_cast<std::size_t>(s.config.occlusion.width) *
                             static_cast<std::size_t>(s.config.occlusion.height);
  c.depth.resize(pixels);
  c.occludees.reserve(n + k);
  c.candidates.reserve(n);
  if (has_stage(s.config.stages, CullStage::occlusion)) {
    c.occludee_sort_buffer.reserve(n + k);
    c.occludee_buckets.resize(depth_sort_max_buckets + 1);
  }
  c.occluders.reserve(n + k);
  c.drawn.assign(n, 0);
  if (has_stage(s.config.stages, CullStage::occlusion)) {
    // Orthographic occluders are re-encoded vertex by vertex (occlusion_stage.cpp).
    std::size_t max_vertices = 0;
    for (const Mesh& m : s.scene->meshes) {
      for (const Primitive& p : m.primitives) max_vertices = std::max(max_vertices, p.positions.size());
    }
    c.ortho_positions.resize(max_vertices);
    c.occluder_objects.reserve(n);
    c.occluder_clusters.reserve(k);
  }
  c.cluster_alive.resize(n);
  // Size the KD-tree/BSP mailbox now so that no frame allocates (one stamp per object).
  c.query_scratch.begin(n);
  return ctx;
}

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
  if (ctx.owner != &s) return CullStatus::context_mismatch;
  if (views.size() > static_cast<std::size_t>(max_views)) return CullStatus::too_many_views;
  if (outputs.size() != views.size() || (!stats.empty() && stats.size() != views.size())) {
    return CullStatus::output_too_small;
  }
  const std::size_t n = s.units.node.size(), nk = s.units.clusters.size();
  for (std::size_t v = 0; v < views.size(); ++v) {
    if (!is_valid(views[v])) return CullStatus::invalid_view;
    if (outputs[v].objects.size() < n || (!outputs[v].clusters.empty() && outputs[v].clusters.size() < nk)) {
      return CullStatus::output_too_small;
    }
  }
  CullStats scratch_stats[max_views];
  detail::StageFrame frames[max_views];
  const bool frustum_on = has_stage(s.config.stages, CullStage::frustum);
  detail::MultiViewVisitor vis;
  vis.views = static_cast<int>(views.size());
  for (std::size_t v = 0; v < views.size(); ++v) {
    detail::StageFrame& f = frames[v];
    f.view = &views[v];
    bool ok = true;
    f.frustum = frustum_from_matrix(views[v].view_projection, views[v].depth, &ok);
    if (!ok) return CullStatus::invalid_view;
    f.perspective = detail::is_perspective(views[v].view_projection);
    f.scratch = &ctx.views[v];
    f.objects = outputs[v].objects.data();
    f.stats = stats.empty() ? &scratch_stats[v] : &stats[v];
    *f.stats = CullStats{};
    f.scratch->survivors.clear();
    f.scratch->survivor_inside.clear();
    std::fill_n(f.objects, n, frustum_on ? CullReason::frustum : CullReason::visible);
    std::fill(f.scratch->cluster_reason.begin(), f.scratch->cluster_reason.end(),
              frustum_on ? CullReason::frustum : CullReason::visible);
    vis.planes[v] = &f.frustum;
    vis.out[v] = f.objects;
    vis.scratch[v] = f.scratch;
    vis.node_hints[v] =
        s.config.plane_coherency && !f.scratch->node_hints.empty() ? f.scratch->node_hints.data() : nullptr;
    vis.object_hints[v] = s.config.plane_coherency ? f.scratch->object_hints.data() : nullptr;
  }
  vis.init_valid();

  // Frustum stage: one traversal for all views.
  const auto t_frustum = detail::Clock::now();
  std::uint64_t fast_kept_triangles = ~std::uint64_t{0};  // set by the BVH fast path
  if (frustum_on) {
    switch (s.config.structure) {
      case CullStructure::flat:
        detail::frustum_flat(s, ctx, vis);
        break;
      case CullStructure::graph:
        detail::frustum_graph(s, vis, ctx.level_mask.data());
        break;
      case CullStructure::bvh:
        if (views.size() == 1 && !s.spatial->flat_bvh.nodes.empty()) {
          const detail::FlatBvhResult r = detail::frustum_flat_bvh(
              s.spatial->flat_bvh, frames[0].frustum, vis.node_hints[0], s.config.simd, *frames[0].scratch,
              frames[0].objects, ctx.containment.data());
          vis.nodes_visited = r.nodes_visited;
          vis.nodes_inside = r.nodes_inside;
          fast_kept_triangles = r.triangles_kept;
          break;
        }
        [[fallthrough]];
      default:
        for (const std::uint32_t o : s.spatial->overflow) {
          const NodeClassification c = vis.classify_primitive(o, s.units.aabb[o], all_planes);
          if (c.containment != Containment::outside) vis.emit(o, c.containment);
        }
        std::visit(
            [&](const auto& index) {
              using T = std::decay_t<decltype(index)>;
              if constexpr (!std::is_same_v<T, std::monostate>) index.frustum(vis, ctx.query_scratch);
            },
            s.spatial->index);
        break;
    }
  } else {
    for (std::size_t v = 0; v < views.size(); ++v) {
      for (std::uint32_t o = 0; o < n; ++o) {
        ctx.views[v].survivors.push_back(o);
        ctx.views[v].survivor_inside.push_back(0);
      }
    }
  }
  const double shared_frustum_ms = detail::ms_since(t_frustum) / static_cast<double>(views.size());

  for (std::size_t v = 0; v < views.size(); ++v) {
    detail::StageFrame& f = frames[v];
    CullStats& st = *f.stats;
    st.nodes_visited = vis.nodes_visited;
    st.nodes_inside = vis.nodes_inside;
    const auto t_clusters = detail::Clock::now();
    if (frustum_on) {
      st.frustum.objects_tested = n;
      st.frustum.objects_culled = n - f.scratch->survivors.size();
      st.frustum.clusters_tested = nk;
      // Culled = total - kept, summed over the survivors only: a pass over every object would
      // cost more than the hierarchical traversal itself at 1M objects.
      std::uint64_t kept_tris = 0, kept_clusters = 0;
      if (nk == 0 && fast_kept_triangles != ~std::uint64_t{0}) {
        kept_tris = fast_kept_triangles;
      } else {
        for (const std::uint32_t o : f.scratch->survivors) {
          kept_tris += s.units.triangles[o];
          kept_clusters += s.units.cluster_begin[o + 1] - s.units.cluster_begin[o];
        }
      }
      st.frustum.triangles_tested = s.total_triangles;
      st.frustum.triangles_culled = s.total_triangles - kept_tris;
      st.frustum.clusters_culled = nk - kept_clusters;
      const std::uint64_t before = st.frustum.objects_culled;
      st.frustum.objects_culled = 0;
      if (nk > 0) detail::frustum_clusters(s, ctx, f);
      st.frustum.objects_culled += before;
    } else {
      for (std::uint32_t o = 0; o < n; ++o) {
        for (std::uint32_t k = s.units.cluster_begin[o]; k < s.units.cluster_begin[o + 1]; ++k) {
          f.scratch->cluster_reason[k] = CullReason::visible;
        }
      }
    }
    st.frustum.ms = shared_frustum_ms + detail::ms_since(t_clusters);

    if (has_stage(s.config.stages, CullStage::portal) && !s.portals.cell_bounds.empty()) {
      const auto t0 = detail::Clock::now();
      detail::count_stage_input(s, *f.scratch, st.portal);
      detail::run_portal_stage(s, ctx, f);
      st.portal.ms = detail::ms_since(t0);
    }
    if (has_stage(s.config.stages, CullStage::backface)) {
      const auto t0 = detail::Clock::now();
      st.backface.objects_tested = f.scratch->survivors.size();
      detail::backface_stage(s, f);
      st.backface.ms = detail::ms_since(t0);
    }
    if (has_stage(s.config.stages, CullStage::occlusion)) {
      const auto t0 = detail::Clock::now();
      detail::count_stage_input(s, *f.scratch, st.occlusion);
      detail::run_occlusion_stage(s, ctx, f);
      st.occlusion.ms = detail::ms_since(t0);
    }
    // Totals and the caller's cluster buffer.
    st.objects_visible = f.scratch->survivors.size();
    // Without clusters, when no stage after the frustum removed anything, the frustum's kept
    // triangles are the total (saves a pass over every survivor).
    const bool frustum_totals = frustum_on && nk == 0 && st.objects_visible == st.frustum.objects_kept();
    if (frustum_totals) st.triangles_visible = st.frustum.triangles_kept();
    for (std::uint32_t o : frustum_totals ? std::span<const std::uint32_t>() : f.scratch->survivors) {
      const std::uint32_t k0 = s.units.cluster_begin[o], k1 = s.units.cluster_begin[o + 1];
      if (k0 == k1) {
        st.triangles_visible += s.units.triangles[o];
        continue;
      }
      for (std::uint32_t k = k0; k < k1; ++k) {
        if (f.scratch->cluster_reason[k] == CullReason::visible) {
          ++st.clusters_visible;
          st.triangles_visible += s.units.clusters[k].triangle_count;
        }
      }
    }
    if (!outputs[v].clusters.empty()) {
      std::copy(f.scratch->cluster_reason.begin(), f.scratch->cluster_reason.end(),
                outputs[v].clusters.begin());
    }
    if (s.config.occlusion.use_previous_visible) {
      std::fill(f.scratch->previous_visible.begin(), f.scratch->previous_visible.end(), 0);
      for (std::uint32_t o : f.scratch->survivors) f.scratch->previous_visible[o] = 1;
      f.scratch->has_previous = true;
    }
  }
  const double total = detail::ms_since(t_start);
  for (std::size_t v = 0; v < views.size(); ++v) frames[v].stats->total_ms = total;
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
  const std::int32_t mesh = impl_->scene->graph.mesh(u.node[object]);
  if (mesh < 0) return detail::no_index;
  const std::uint32_t p0 = u.mesh_prim_begin[static_cast<std::size_t>(mesh)];
  const std::uint32_t p1 = u.mesh_prim_begin[static_cast<std::size_t>(mesh) + 1];
  if (p0 + primitive >= p1) return detail::no_index;
  const std::uint32_t off = u.prim_tri_begin[p0 + primitive];
  if (off == detail::no_index) return detail::no_index;
  const std::size_t tris =
      impl_->scene->meshes[static_cast<std::size_t>(mesh)].primitives[primitive].triangle_count();
  if (local_triangle >= tris) return detail::no_index;
  return u.cluster_begin[object] + u.tri_cluster[off + local_triangle];
}
std::uint32_t Culler::object_cell(std::uint32_t o) const noexcept {
  return impl_->units.cell[o];
}
double Culler::build_ms() const noexcept {
  return impl_->build_ms;
}

namespace {
template <class T>
std::size_t vec_bytes(const std::vector<T>& v) noexcept {
  return v.capacity() * sizeof(T);
}

// Records every node the index reaches with its depth, carried in the plane mask the index hands
// from parent to children (the mask is opaque to the indices): root = all_planes -> depth 0,
// children get depth + 1. Nodes below max_depth are pruned; primitives are never emitted.
struct NodeRecorder {
  std::uint32_t max_depth;
  std::vector<StructureNode>* out;
  NodeClassification classify_node(NodeIndex, const Aabb& box, PlaneMask mask) {
    const std::uint32_t depth = mask == all_planes ? 0u : mask;
    out->push_back({box, depth});
    if (depth >= max_depth) return {Containment::outside, 0};
    return {Containment::intersecting, depth + 1u};
  }
  NodeClassification classify_primitive(PrimitiveId, const Aabb&, PlaneMask) {
    return {Containment::outside, 0};
  }
  void emit(PrimitiveId, Containment) {}
};
}  // namespace

std::size_t Culler::structure_bytes() const noexcept {
  const CullerImpl& s = *impl_;
  const detail::CullUnits& u = s.units;
  switch (s.config.structure) {
    case CullStructure::flat:
      return vec_bytes(u.cx) + vec_bytes(u.cy) + vec_bytes(u.cz) + vec_bytes(u.ex) + vec_bytes(u.ey) +
             vec_bytes(u.ez);
    case CullStructure::graph: {
      const detail::GraphHierarchy& h = s.graph;
      return vec_bytes(h.skip) + vec_bytes(h.depth) + vec_bytes(h.object) + vec_bytes(h.object_begin) +
             vec_bytes(h.preorder_objects) + vec_bytes(h.sub_sphere) + vec_bytes(h.own_sphere) +
             vec_bytes(h.sub_aabb) + vec_bytes(h.own_aabb) + vec_bytes(h.sub_obb) + vec_bytes(h.own_obb);
    }
    default:
      break;
  }
  std::size_t b = vec_bytes(s.spatial->overflow) + s.spatial->flat_bvh.bytes();
  b += std::visit(
      [](const auto& index) -> std::size_t {
        if constexpr (std::is_same_v<std::decay_t<decltype(index)>, std::monostate>) {
          return 0;
        } else {
          return index.stats().bytes;
        }
      },
      s.spatial->index);
  return b;
}

std::size_t Culler::memory_bytes() const noexcept {
  const CullerImpl& s = *impl_;
  const detail::CullUnits& u = s.units;
  std::size_t b = vec_bytes(u.node) + vec_bytes(u.object_of_node) + vec_bytes(u.aabb) + vec_bytes(u.sphere) +
                  vec_bytes(u.obb) + vec_bytes(u.triangles) + vec_bytes(u.cluster_begin) + vec_bytes(u.cell) +
                  vec_bytes(u.touch_begin) + vec_bytes(u.touch_cells) + vec_bytes(u.clusters) +
                  vec_bytes(u.cluster_local) + vec_bytes(u.local_index_begin) + vec_bytes(u.local_indices) +
                  vec_bytes(u.kcx) + vec_bytes(u.kcy) + vec_bytes(u.kcz) + vec_bytes(u.kex) +
                  vec_bytes(u.key) + vec_bytes(u.kez) + vec_bytes(u.mesh_prim_begin) +
                  vec_bytes(u.prim_tri_begin) + vec_bytes(u.tri_cluster) + vec_bytes(u.mesh_cluster_first) +
                  vec_bytes(u.local_primitive);
  const detail::PortalGraph& g = s.portals;
  b += vec_bytes(g.cell_portal_begin) + vec_bytes(g.links) + vec_bytes(g.polygon_points) +
       vec_bytes(g.polygon_begin) + vec_bytes(g.cell_bounds) + vec_bytes(g.portal_plane);
  // The flat SoA is part of the units; count it once.
  if (s.config.structure != CullStructure::flat) {
    b += vec_bytes(u.cx) + vec_bytes(u.cy) + vec_bytes(u.cz) + vec_bytes(u.ex) + vec_bytes(u.ey) +
         vec_bytes(u.ez);
  }
  return b + structure_bytes();
}

void Culler::structure_nodes(std::uint32_t max_depth, std::vector<StructureNode>& out) const {
  const CullerImpl& s = *impl_;
  if (s.config.structure == CullStructure::flat) return;
  if (s.config.structure == CullStructure::graph) {
    const detail::GraphHierarchy& h = s.graph;
    for (std::size_t p = 0; p < h.skip.size(); ++p) {
      if (h.depth[p] <= max_depth && !h.sub_aabb[p].empty()) out.push_back({h.sub_aabb[p], h.depth[p]});
    }
    return;
  }
  NodeRecorder rec{max_depth, &out};
  QueryScratch scratch;
  std::visit(
      [&](const auto& index) {
        using T = std::decay_t<decltype(index)>;
        if constexpr (!std::is_same_v<T, std::monostate>) index.frustum(rec, scratch);
      },
      s.spatial->index);
}

}  // namespace cullkit
