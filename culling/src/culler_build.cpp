// Culler::build (units, hierarchy, portal graph, the configured spatial structure) and
// Culler::make_context (every per-frame buffer sized up front).
#include "culler_impl.hpp"
#include "spatial_structures.hpp"

#include <cullkit/culling/depth_sort.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <span>
#include <stdexcept>
#include <string>
#include <variant>

namespace cullkit {
namespace detail {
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

// KD-tree/BSP oversize rule: moves the objects whose box diagonal exceeds 1/4 of the scene's out
// of `prims` into `overflow` (see SpatialStructures::overflow for why).
void split_oversize_objects(std::vector<BoxPrimitive>& prims, std::vector<std::uint32_t>& overflow) {
  if (prims.size() <= 1) return;
  Aabb all;
  for (const BoxPrimitive& p : prims) all.expand(p.bounds);
  const float limit = 0.25f * glm::length(all.max - all.min);
  std::vector<BoxPrimitive> kept;
  kept.reserve(prims.size());
  for (const BoxPrimitive& p : prims) {
    if (glm::length(p.bounds.max - p.bounds.min) > limit) {
      overflow.push_back(p.id);
    } else {
      kept.push_back(p);
    }
  }
  prims = std::move(kept);
}

}  // namespace

void build_flat_bvh(std::span<const BoxPrimitive> prims, std::uint32_t leaf,
                    std::span<const std::uint32_t> object_triangles, std::size_t ids_total, FlatBvh& out) {
  out = FlatBvh{};
  if (prims.empty()) return;
  BvhConfig bc;
  bc.max_leaf_size = leaf;
  bc.intersection_cost = FlatBvh::box_cost;
  Bvh bvh;
  try {
    bvh = Bvh::build(prims, bc);
  } catch (const SpatialBuildError& e) {
    throw std::invalid_argument(std::string("building the bvh for culling failed: ") + e.what());
  }
  // The fast-path layout is all cull() reads: the index itself is not kept.
  out.build(bvh, object_triangles, ids_total);
}

std::size_t build_spatial_structures(const CullerConfig& config, const CullUnits& units, DynamicState& dyn,
                                     SpatialStructures& out) {
  // Objects with empty bounds (no triangles) are never visible and stay out of the index, as do
  // removed ones.
  std::vector<BoxPrimitive> prims;
  prims.reserve(units.node.size());
  for (std::uint32_t o = 0; o < units.node.size(); ++o) {
    if (!units.aabb[o].empty() && dyn.state[o] == DynamicState::live) prims.push_back({o, units.aabb[o]});
  }
  if (config.structure == CullStructure::kdtree || config.structure == CullStructure::bsp) {
    split_oversize_objects(prims, out.overflow);
    for (const std::uint32_t o : out.overflow) dyn.tree_ref[o] = DynamicState::overflow;
  }
  const std::uint32_t leaf = std::max<std::uint32_t>(1, config.leaf_size);
  if (config.structure == CullStructure::bvh) {
    // Every object goes into the static tree (movers are refit there); the moving tree starts
    // empty and takes the objects added until the next full build.
    build_flat_bvh(prims, leaf, units.triangles, units.node.size(), out.flat_bvh);
    out.moving_bvh = FlatBvh{};
    return out.flat_bvh.nodes.size();
  }
  if (prims.empty()) return 0;  // an empty scene keeps the empty variant: nothing to traverse
  try {
    build_spatial_index(config.structure, prims, leaf, out);
  } catch (const SpatialBuildError& e) {
    throw std::invalid_argument(std::string("building the ") + to_string(config.structure) +
                                " for culling failed: " + e.what());
  }
  // Loose trees hand out handle i for input i; the KD-tree and BSP refer to their inputs.
  for (std::size_t i = 0; i < prims.size(); ++i) {
    dyn.tree_ref[prims[i].id] =
        (config.structure == CullStructure::octree || config.structure == CullStructure::quadtree)
            ? static_cast<std::uint32_t>(i)
            : 0u;
  }
  std::size_t nodes = 0;
  visit_spatial_index(out, [&](const auto& index) {
    if constexpr (requires { index.allocated_nodes(); }) {
      nodes = index.allocated_nodes();
    } else {
      nodes = index.stats().nodes;
    }
  });
  return nodes;
}

namespace {

// Throws std::invalid_argument naming the first setting Culler::build cannot accept.
void validate_config(const Scene& scene, const CullerConfig& config) {
  const OcclusionConfig& oc = config.occlusion;
  if (oc.width < 16 || oc.width > 4096 || oc.height < 16 || oc.height > 4096) {
    throw std::invalid_argument("OcclusionConfig size must be within [16, 4096] per axis (got " +
                                std::to_string(oc.width) + "x" + std::to_string(oc.height) + ")");
  }
  if (oc.batch_size == 0) throw std::invalid_argument("OcclusionConfig::batch_size must be > 0");
  if (!(oc.min_occluder_area >= 0.0f) || !(oc.min_occluder_pixels_per_triangle >= 0.0f) ||
      !std::isfinite(oc.min_occluder_area) || !std::isfinite(oc.min_occluder_pixels_per_triangle)) {
    throw std::invalid_argument(
        "OcclusionConfig::min_occluder_area and min_occluder_pixels_per_triangle must be finite and >= 0");
  }
  if (!(oc.futile_fraction >= 0.0f && oc.futile_fraction <= 1.0f) ||
      !(oc.reprobe_degrees >= 0.0f && oc.reprobe_degrees <= 180.0f) || oc.max_rest_doublings > 16) {
    throw std::invalid_argument(
        "OcclusionConfig rest settings out of range: futile_fraction must be in [0, 1], reprobe_degrees in "
        "[0, 180], max_rest_doublings <= 16");
  }
  if (!(oc.union_pixels_per_triangle >= 0.0f) || !std::isfinite(oc.union_pixels_per_triangle)) {
    throw std::invalid_argument("OcclusionConfig::union_pixels_per_triangle must be finite and >= 0");
  }
  if (config.portals.max_depth < 1 || config.portals.max_frusta < 1) {
    throw std::invalid_argument("PortalConfig limits must be >= 1");
  }
  if (scene.graph.size() > 0xfffffff0u)
    throw std::invalid_argument("scene has too many nodes for 32-bit ids");
  if (config.clusters.enabled && !config.clusters.per_mesh.empty() &&
      config.clusters.per_mesh.size() != scene.meshes.size()) {
    throw std::invalid_argument("ClusterConfig::per_mesh has " +
                                std::to_string(config.clusters.per_mesh.size()) + " entries for " +
                                std::to_string(scene.meshes.size()) + " meshes (empty, or one per mesh)");
  }
}

// A number no other build of this process has had (contexts carry it; 0 is never handed out).
std::uint64_t next_generation() noexcept {
  static std::atomic<std::uint64_t> counter{0};
  return counter.fetch_add(1, std::memory_order_relaxed) + 1;
}

}  // namespace
}  // namespace detail

Culler Culler::build(const Scene& scene, const CullerConfig& config) {
  const auto t0 = detail::Clock::now();
  auto impl = std::make_unique<Impl>();
  impl->config = config;
  detail::validate_config(scene, config);
  detail::check_scene(scene);
  impl->generation = detail::next_generation();
  impl->revision = scene.graph.structure_revision().observe();
  impl->built_revision = scene.graph.structure_revision().value();
  // cull() reads only what the build copies: units, structures and, for the occlusion stage, the
  // snapshot; never the caller's scene.
  detail::take_snapshot(scene, has_stage(config.stages, CullStage::occlusion), impl->snapshot);
  impl->scene = &impl->snapshot.scene;
  detail::build_units(scene, config.clusters, impl->units);
  for (std::uint32_t id : config.occlusion.designated_occluders) {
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
  detail::init_dynamic_state(*impl);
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
    case CullStructure::bvh:
      detail::rebuild_structure(*impl);
      break;
    default:
      throw std::invalid_argument(std::string("structure '") + to_string(config.structure) +
                                  "' is not available in this build");
  }
  impl->build_ms = detail::ms_since(t0);
  return Culler(std::move(impl));
}

CullContext Culler::make_context() const {
  CullContext ctx;
  detail::size_context(*impl_, *ctx.impl_);
  return ctx;
}

namespace detail {

void size_context(const CullerImpl& s, ContextImpl& c) {
  // Every buffer is sized afresh: after adds or a rebuild a context starts over like a new one
  // (coherency hints and last frame's visible set are only hints).
  c.generation = s.generation;
  c.layout = s.dyn.layout;
  for (auto& v : c.views) {
    v.has_previous = false;
    v.bvh_stamp_valid = false;
  }
  // Per-id buffers hold context_ids entries, so that adds below it do not make contexts grow.
  const std::size_t ids = s.units.node.size(), k = s.units.clusters.size();
  const std::size_t n = std::max(ids, s.dyn.context_ids);
  std::size_t max_clusters_per_object = 0;
  for (std::size_t o = 0; o < ids; ++o) {
    max_clusters_per_object = std::max<std::size_t>(max_clusters_per_object,
                                                    s.units.cluster_begin[o + 1] - s.units.cluster_begin[o]);
  }
  c.containment.resize(std::max(n, max_clusters_per_object));
  c.ids.resize(std::max(n, max_clusters_per_object));
  c.level_mask.resize(s.graph.max_depth + 2);
  for (auto& v : c.views) {
    v.survivors.clear();
    v.survivor_inside.clear();
    v.survivors.reserve(n);
    v.survivor_inside.reserve(n);
    v.node_hints.assign(s.structure_nodes, 0);
    v.object_hints.assign(n, 0);
    v.cluster_reason.assign(k, CullReason::visible);
    v.previous_visible.assign(n, 0);
    if (has_stage(s.config.stages, CullStage::occlusion) && s.spatial) {
      v.node_stamp.assign(s.spatial->flat_bvh.nodes.size(), 0u);
      v.bvh_stamp = 0;
    }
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
  c.depth_readback.resize(pixels);
  c.occludees.reserve(n + k);
  c.candidates.reserve(n + k);  // objects and clusters
  if (has_stage(s.config.stages, CullStage::occlusion)) {
    c.occludee_sort_buffer.reserve(n + k);
    c.occludee_buckets.resize(depth_sort_max_buckets + 1);
  }
  c.occluders.reserve(n + k);
  c.drawn.assign(n, 0);
  c.cluster_drawn.assign(k, 0);
  if (has_stage(s.config.stages, CullStage::occlusion)) c.unit_state.assign(n, 0);
  if (has_stage(s.config.stages, CullStage::occlusion)) {
    // The occlusion buffer's vertex and triangle scratch is sized for the largest primitive now
    // (a draw is at most one primitive), so no frame grows it.
    std::size_t max_vertices = 0, max_triangles = 0;
    for (const Mesh& m : s.snapshot.scene.meshes) {
      for (const Primitive& p : m.primitives) {
        max_vertices = std::max(max_vertices, p.positions.size());
        max_triangles = std::max(max_triangles, p.indices.size() / 3);
      }
    }
    (void)c.occlusion.resize(s.config.occlusion.width, s.config.occlusion.height,
                             s.config.simd);  // size checked in build()
    c.occlusion.reserve_vertices(std::max(max_vertices, s.dyn.max_occluder_vertices));
    // Union coverage draws only meshes of the scene (engine occluder spans carry no adjacency).
    c.occlusion.reserve_triangles(max_triangles);
    c.occluder_objects.reserve(n);
    c.occluder_clusters.reserve(k);
  }
  // Size the KD-tree/BSP mailbox now so that no frame allocates (one stamp per object).
  c.query_scratch.begin(n);
}

}  // namespace detail

}  // namespace cullkit
