// The engine object API: add_object(), remove_object() and set_world() record changes; update()
// applies them to the object arrays, the clusters and the configured structure (BVH refit and
// rebuild, loose-tree moves, the side list beside KD-tree, BSP and graph). The update model is
// documented in culler.hpp ("Engine objects and the update model").
#include "culler_impl.hpp"
#include "spatial_structures.hpp"

#include <cullkit/scene/aabb_transform_finite.hpp>

#include <algorithm>
#include <cmath>
#include <system_error>
#include <variant>

namespace cullkit {
namespace detail {
namespace {

bool finite_matrix(const glm::mat4& m) noexcept {
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) {
      if (!std::isfinite(m[c][r])) return false;
    }
  }
  return true;
}

// True when `world` maps `local` to a finite box (so transform() cannot overflow float) and its
// last row is finite: each row's |t| + reach * sum |m| stays below 1e38 (NaN fails the test).
// add_object() checks with it; set_world() checks the world box it computes instead
// (transform_finite).
bool maps_finite(const Aabb& local, const glm::mat4& world) noexcept {
  const glm::vec3 l = glm::max(glm::max(glm::abs(local.min), glm::abs(local.max)), glm::vec3(1.0f));
  const float reach = std::max(std::max(l.x, l.y), l.z);
  for (int r = 0; r < 3; ++r) {
    const float s = std::fabs(world[3][r]) +
                    reach * (std::fabs(world[0][r]) + std::fabs(world[1][r]) + std::fabs(world[2][r]));
    if (!(s < 1e38f)) return false;
  }
  return std::isfinite(world[0][3]) && std::isfinite(world[1][3]) && std::isfinite(world[2][3]) &&
         std::isfinite(world[3][3]);
}

bool finite_box(const Aabb& b) noexcept {
  return std::isfinite(b.min.x) && std::isfinite(b.min.y) && std::isfinite(b.min.z) &&
         std::isfinite(b.max.x) && std::isfinite(b.max.y) && std::isfinite(b.max.z);
}

// Writes object o's world box into the flat SoA (negative extents mark an empty box).
void write_object_soa(CullUnits& u, std::uint32_t o) noexcept {
  const Aabb& b = u.aabb[o];
  if (b.empty()) {
    u.cx[o] = u.cy[o] = u.cz[o] = 0.0f;
    u.ex[o] = u.ey[o] = u.ez[o] = -1.0f;
    return;
  }
  const glm::vec3 c = b.center(), e = b.half_extents();
  u.cx[o] = c.x, u.cy[o] = c.y, u.cz[o] = c.z, u.ex[o] = e.x, u.ey[o] = e.y, u.ez[o] = e.z;
}

// Re-derives object o's clusters from the mesh's shared local clusters under its new matrix.
void move_clusters(CullUnits& u, std::uint32_t o) noexcept {
  const std::uint32_t k0 = u.cluster_begin[o], k1 = u.cluster_begin[o + 1];
  if (k0 == k1) return;
  const glm::mat4& w = u.world[o];
  const bool similar = is_similarity(glm::mat3(w));
  for (std::uint32_t k = k0; k < k1; ++k) {
    ClusterInfo& ci = u.clusters[k];
    place_cluster(u, u.cluster_local[k], w, similar, ci);
    const glm::vec3 c = ci.aabb.center(), e = ci.aabb.half_extents();
    u.kcx[k] = c.x, u.kcy[k] = c.y, u.kcz[k] = c.z, u.kex[k] = e.x, u.key[k] = e.y, u.kez[k] = e.z;
  }
}

void side_add(DynamicState& d, std::uint32_t o) {
  if (d.side_pos[o] != no_index) return;
  d.side_pos[o] = static_cast<std::uint32_t>(d.side.size());
  d.side.push_back(o);  // capacity: one per id (reserved with the id arrays)
}

void side_remove(DynamicState& d, std::uint32_t o) noexcept {
  const std::uint32_t p = d.side_pos[o];
  if (p == no_index) return;
  const std::uint32_t last = d.side.back();
  d.side[p] = last;
  d.side_pos[last] = p;
  d.side.pop_back();
  d.side_pos[o] = no_index;
}

void detach(DynamicState& d, std::uint32_t o) noexcept {
  if (d.detached[o] != 0) return;
  d.detached[o] = 1;
  ++d.detached_count;
}

// True for the structures whose built index is kept static (moved objects detach from it).
bool static_index(CullStructure s) noexcept {
  return s == CullStructure::kdtree || s == CullStructure::bsp || s == CullStructure::graph;
}

bool loose_index(CullStructure s) noexcept {
  return s == CullStructure::octree || s == CullStructure::quadtree;
}

// Runs f(tree) on the loose octree or quadtree (nothing for other structures).
template <class F>
void with_loose_tree(SpatialStructures& s, F&& f) {
  if (auto* t = std::get_if<LooseOctree>(&s.index)) f(*t);
  if (auto* t = std::get_if<LooseQuadtree>(&s.index)) f(*t);
}

// Ids the structure no longer refers to become reusable (objects with clusters never are: their
// cluster range is fixed by the id).
void release_id(CullerImpl& c, std::uint32_t o) {
  DynamicState& d = c.dyn;
  d.state[o] = DynamicState::free_id;
  if (c.units.cluster_begin[o] == c.units.cluster_begin[o + 1]) d.free_ids.push_back(o);
}

// Applies a removal to the structure.
void apply_remove(CullerImpl& c, std::uint32_t o) {
  DynamicState& d = c.dyn;
  CullUnits& u = c.units;
  const CullStructure st = c.config.structure;
  bool referenced = false;
  if (loose_index(st)) {
    if (d.tree_ref[o] != no_index) {
      with_loose_tree(*c.spatial, [&](auto& tree) {
        if (tree.in_overflow(d.tree_ref[o])) --d.loose_overflow;
        (void)tree.remove(d.tree_ref[o]);
      });
      d.tree_ref[o] = no_index;
    }
  } else if (st == CullStructure::bvh) {
    // Its slot is emptied (traversals skip it), so no structure refers to the id any more.
    if (c.spatial->flat_bvh.holds(o)) {
      c.spatial->flat_bvh.kill(o);
      d.static_changed = true;
    }
    if (c.spatial->moving_bvh.holds(o)) c.spatial->moving_bvh.kill(o);
  } else if (static_index(st)) {
    if (d.tree_ref[o] != no_index) {
      detach(d, o);
      ++d.removed_in_tree;
      referenced = true;
    }
  }
  side_remove(d, o);
  u.aabb[o] = Aabb{};
  write_object_soa(u, o);
  c.total_triangles -= u.triangles[o];
  u.triangles[o] = 0;
  u.cell[o] = no_index;
  if (u.node[o] != invalid_node && u.node[o] < u.object_of_node.size())
    u.object_of_node[u.node[o]] = no_index;
  u.node[o] = invalid_node;
  d.occluder[o] = OccluderMesh{};
  if (referenced) {
    d.quarantine.push_back(o);
  } else if (c.background) {
    // The worker's snapshot may hold the id: not handed out again before its swap empties the slot.
    d.state[o] = DynamicState::free_id;
    d.held_ids.push_back(o);
  } else {
    release_id(c, o);
  }
}

// Asks for the cache line apply_move() will read first for object o: its static-tree slot.
void prefetch_slot(const CullerImpl& c, std::uint32_t o) noexcept {
  if (c.config.structure == CullStructure::bvh) {
    const FlatBvh& fb = c.spatial->flat_bvh;
    if (o < fb.slot_of.size()) __builtin_prefetch(&fb.slot_of[o]);
  }
}

// Asks for the cache lines apply_move() will write for object o: its world box and, its slot
// index being fetched by prefetch_slot() a few moves earlier, the slot's box and leaf.
void prefetch_move(const CullerImpl& c, std::uint32_t o) noexcept {
  __builtin_prefetch(&c.units.aabb[o], 1);
  if (c.config.structure == CullStructure::bvh) {
    const FlatBvh& fb = c.spatial->flat_bvh;
    if (o < fb.slot_of.size() && fb.slot_of[o] != no_index) {
      __builtin_prefetch(&fb.slot_box[fb.slot_of[o]], 1);
      __builtin_prefetch(&fb.leaf_of_slot[fb.slot_of[o]]);
    }
  }
}

// Applies a new matrix (already in units.world; `box` = its world box) to object o and its
// structure entry.
void apply_move(CullerImpl& c, std::uint32_t o, const Aabb& box) {
  DynamicState& d = c.dyn;
  CullUnits& u = c.units;
  u.aabb[o] = box;
  const CullStructure st = c.config.structure;
  if (st == CullStructure::flat) write_object_soa(u, o);  // only the flat traversal reads it
  if (!u.clusters.empty()) move_clusters(u, o);
  // Its cell and the cells it touches were decided for the old box: left to the frustum stage.
  if (!c.portals.cell_bounds.empty()) u.cell[o] = no_index;
  if (loose_index(st)) {
    if (d.tree_ref[o] != no_index) {
      with_loose_tree(*c.spatial, [&](auto& tree) {
        const bool was = tree.in_overflow(d.tree_ref[o]);
        (void)tree.move(d.tree_ref[o], u.aabb[o]);
        const bool now = tree.in_overflow(d.tree_ref[o]);
        d.loose_overflow = d.loose_overflow + (now ? 1u : 0u) - (was ? 1u : 0u);
      });
    }
  } else if (st == CullStructure::bvh) {
    // In the moving tree: refit in place. Otherwise it leaves the static tree (if there) and
    // waits in the side list for the next rebuild of the moving tree.
    FlatBvh& mb = c.spatial->moving_bvh;
    if (mb.holds(o)) {
      mb.mark_moved(o, box);
      return;
    }
    FlatBvh& fb = c.spatial->flat_bvh;
    if (fb.holds(o)) {
      fb.mark_moved(o, box);
      d.static_changed = true;
      return;
    }
    if (d.bvh_built) side_add(d, o);
  } else if (static_index(st)) {
    if (d.tree_ref[o] == 0) {
      detach(d, o);
      side_add(d, o);
    }
  }
}

// Applies an addition: the object's world box, then its structure entry (false: the structure
// must be built, there is none yet).
bool apply_add(CullerImpl& c, std::uint32_t o) {
  DynamicState& d = c.dyn;
  CullUnits& u = c.units;
  u.aabb[o] = transform(u.local_aabb[o], u.world[o]);
  const CullStructure st = c.config.structure;
  if (st == CullStructure::flat) {
    write_object_soa(u, o);
    return true;
  }
  if (loose_index(st)) {
    bool built = false;
    with_loose_tree(*c.spatial, [&](auto& tree) {
      built = true;
      ObjectHandle h;
      if (tree.insert(o, u.aabb[o], h) == UpdateStatus::ok) {
        d.tree_ref[o] = h;
        if (tree.in_overflow(h)) ++d.loose_overflow;
      }
    });
    return built;
  }
  const bool built =
      st == CullStructure::bvh ? d.bvh_built : !std::holds_alternative<std::monostate>(c.spatial->index);
  if (st != CullStructure::graph && !built) return false;
  side_add(d, o);
  return true;
}

// Rebuilds the BVH's moving tree over its live members and the side list (objects that left the
// static tree or were added since), emptying the side list. O(m log m) for m moving objects.
void rebuild_moving_tree(CullerImpl& c) {
  DynamicState& d = c.dyn;
  const CullUnits& u = c.units;
  FlatBvh& mb = c.spatial->moving_bvh;
  std::vector<BoxPrimitive> prims;
  prims.reserve(mb.live() + d.side.size());
  for (std::size_t i = 0; i < mb.ids.size(); ++i) {
    if (mb.ex[i] >= 0.0f) prims.push_back({mb.ids[i], u.aabb[mb.ids[i]]});
  }
  for (const std::uint32_t o : d.side) {
    d.side_pos[o] = no_index;
    if (!u.aabb[o].empty()) prims.push_back({o, u.aabb[o]});
  }
  d.side.clear();
  build_flat_bvh(prims, std::max<std::uint32_t>(1, c.config.leaf_size), u.triangles, u.node.size(), mb);
  d.bvh_built_sah = d.bvh_sah = mb.refit();
}

// Members of the moving tree and side list that have settled (not moved for settle_updates).
std::size_t settled_moving(const CullerImpl& c) {
  const DynamicState& d = c.dyn;
  const FlatBvh& mb = c.spatial->moving_bvh;
  std::size_t settled = 0;
  for (std::size_t i = 0; i < mb.ids.size(); ++i) {
    if (mb.ex[i] >= 0.0f && !d.moved_recently(mb.ids[i])) ++settled;
  }
  for (const std::uint32_t o : d.side) settled += d.moved_recently(o) ? 0 : 1;
  return settled;
}

// SAH cost of the two trees culled side by side (traversal and intersection cost 1, relative to
// the area of the union of their roots): what a frustum query costs against a fresh single tree.
double bvh_sah_cost(const SpatialStructures& s) noexcept {
  Aabb all;
  double weighted = 0.0;
  for (const FlatBvh* t : {&s.flat_bvh, &s.moving_bvh}) {
    if (t->nodes.empty()) continue;
    all.expand(t->nodes[0].box);
    weighted += std::max(0.0, t->weighted_area);
  }
  if (all.empty()) return 0.0;
  const glm::dvec3 e = glm::dvec3(all.max) - glm::dvec3(all.min);
  const double area = 2.0 * (e.x * e.y + e.y * e.z + e.z * e.x);
  return area > 0.0 ? weighted / area
                    : static_cast<double>(s.flat_bvh.nodes.size() + s.moving_bvh.nodes.size());
}

}  // namespace

void rebuild_structure(CullerImpl& c);

namespace {

// Starts a full BVH rebuild on a worker thread over a snapshot of every live object's box (the
// update's own moves included). One at a time; the current trees stay in use until the swap.
// Without a thread (std::system_error) it rebuilds synchronously. O(objects) copying here.
void start_background_rebuild(CullerImpl& c) {
  if (c.background) return;
  const CullUnits& u = c.units;
  const DynamicState& d = c.dyn;
  auto job = std::make_unique<BackgroundBuild>();
  job->prims.reserve(u.node.size());
  for (std::uint32_t o = 0; o < u.node.size(); ++o) {
    if (d.state[o] == DynamicState::live && !u.aabb[o].empty()) job->prims.push_back({o, u.aabb[o]});
  }
  job->triangles = u.triangles;
  job->ids_total = u.node.size();
  job->leaf = std::max<std::uint32_t>(1, c.config.leaf_size);
  job->snapshot_update = d.updates;
  BackgroundBuild* const j = job.get();
  try {
    job->worker = std::thread([j] {
      // Touches only *j: the snapshot in, the tree out, then the hand-over flag.
      try {
        build_flat_bvh(j->prims, j->leaf, j->triangles, j->ids_total, j->tree);
        j->built_sah = j->tree.refit();  // no slot marked: node boxes and SAH sum as built
      } catch (...) {
        j->failed = true;
      }
      j->done.store(true, std::memory_order_release);
    });
  } catch (const std::system_error&) {
    rebuild_structure(c);
    return;
  }
  c.background = std::move(job);
}

// Swaps a finished background build in: the new static tree takes every object of the snapshot;
// objects removed since are emptied from it (their held ids become reusable), objects moved since
// are marked so that the refit below gives them their current boxes, and objects added since
// (outside the snapshot) go to the side list. The old moving tree is dropped. A failed build is
// redone synchronously (throwing as a build does).
void install_background_rebuild(CullerImpl& c) {
  std::unique_ptr<BackgroundBuild> job = std::move(c.background);
  job->worker.join();
  if (job->failed) {
    rebuild_structure(c);
    return;
  }
  DynamicState& d = c.dyn;
  CullUnits& u = c.units;
  SpatialStructures& s = *c.spatial;
  FlatBvh& nt = job->tree;
  const auto ids = static_cast<std::uint32_t>(u.node.size());
  if (!nt.nodes.empty()) nt.slot_of.resize(ids, no_index);
  for (const std::uint32_t o : d.held_ids) {
    if (nt.holds(o)) nt.kill(o);
    release_id(c, o);
  }
  d.held_ids.clear();
  for (std::uint32_t o = 0; o < ids && o < job->ids_total; ++o) {
    if (d.move_stamp[o] > job->snapshot_update && nt.holds(o)) nt.mark_moved(o, u.aabb[o]);
  }
  // Objects in neither the new tree nor the snapshot: added since it was taken.
  std::vector<std::uint32_t> outside;  // a rebuild may allocate
  const FlatBvh& mb = s.moving_bvh;
  for (std::size_t i = 0; i < mb.ids.size(); ++i) {
    const std::uint32_t o = mb.ids[i];
    if (mb.slot_of[o] == i && d.state[o] == DynamicState::live && !nt.holds(o)) outside.push_back(o);
  }
  for (const std::uint32_t o : d.side) {
    d.side_pos[o] = no_index;
    if (d.state[o] == DynamicState::live && !nt.holds(o)) outside.push_back(o);
  }
  d.side.clear();
  s.flat_bvh = std::move(nt);
  s.moving_bvh = FlatBvh{};
  for (const std::uint32_t o : outside) side_add(d, o);
  d.static_built_sah = job->built_sah;
  d.static_sah = s.flat_bvh.refit();
  d.static_changed = false;
  d.bvh_built_sah = d.bvh_sah = 0.0;
  c.structure_nodes = s.flat_bvh.nodes.size();
  ++d.layout;  // contexts' per-node hints follow the new tree
}

// A full BVH rebuild: on the worker when configured, else here.
void full_bvh_rebuild(CullerImpl& c, UpdateStats& st) {
  if (c.config.background_rebuild) {
    start_background_rebuild(c);
    st.rebuilt = c.background == nullptr;  // true only when it fell back to a synchronous build
  } else {
    rebuild_structure(c);
    st.rebuilt = true;
  }
}

}  // namespace

// Rebuilds the configured structure over every live object (not the graph: its hierarchy is the
// scene's, kept with its side list).
void rebuild_structure(CullerImpl& c) {
  DynamicState& d = c.dyn;
  SpatialStructures& s = *c.spatial;
  c.background.reset();  // a build in flight is superseded (joined; its snapshot is older)
  for (const std::uint32_t o : d.held_ids) release_id(c, o);
  d.held_ids.clear();
  s.index = std::monostate{};
  s.overflow.clear();
  s.flat_bvh = FlatBvh{};
  s.moving_bvh = FlatBvh{};
  std::fill(d.tree_ref.begin(), d.tree_ref.end(), no_index);
  c.structure_nodes = build_spatial_structures(c.config, c.units, d, s);
  for (const std::uint32_t o : d.side) d.side_pos[o] = no_index;
  d.side.clear();
  std::fill(d.detached.begin(), d.detached.end(), std::uint8_t{0});
  d.detached_count = 0;
  d.removed_in_tree = 0;
  d.loose_overflow = 0;
  for (const std::uint32_t o : d.quarantine) release_id(c, o);
  d.quarantine.clear();
  if (c.config.structure == CullStructure::bvh) {
    d.bvh_built = true;
    d.static_built_sah = d.static_sah = s.flat_bvh.refit();
    d.bvh_built_sah = d.bvh_sah = s.moving_bvh.refit();
    d.static_changed = false;
  }
  with_loose_tree(s, [&](const auto& tree) {
    for (std::uint32_t o = 0; o < d.tree_ref.size(); ++o) {
      if (d.tree_ref[o] != no_index && tree.in_overflow(d.tree_ref[o])) ++d.loose_overflow;
    }
  });
  ++d.layout;
}

void init_dynamic_state(CullerImpl& c) {
  DynamicState& d = c.dyn;
  const std::size_t n = c.units.node.size();
  d.state.assign(n, DynamicState::live);
  d.move_stamp.assign(n, 0);
  d.detached.assign(n, 0);
  d.side_pos.assign(n, no_index);
  d.occluder.assign(n, OccluderMesh{});
  d.moved.reserve(n);
  d.side.reserve(n);
  d.context_ids = n;
  // Every object of a scene is in the graph hierarchy; the spatial indices set their own.
  d.tree_ref.assign(n, c.config.structure == CullStructure::graph ? 0u : no_index);
}

}  // namespace detail

const char* to_string(ObjectStatus s) noexcept {
  switch (s) {
    case ObjectStatus::ok:
      return "ok";
    case ObjectStatus::invalid_id:
      return "no live object has this id";
    case ObjectStatus::non_finite:
      return "a matrix entry, bound or occluder position is NaN or infinite";
    case ObjectStatus::invalid_mesh:
      return "occluder indices out of range or not a multiple of 3, or no bounds";
    case ObjectStatus::full:
      return "too many objects for 32-bit ids";
  }
  return "unknown";
}

Culler Culler::create(const CullerConfig& config) {
  return build(Scene{}, config);
}

void Culler::reserve_objects(std::size_t objects) {
  detail::CullerImpl& c = *impl_;
  detail::CullUnits& u = c.units;
  detail::DynamicState& d = c.dyn;
  for (auto* v : {&u.cx, &u.cy, &u.cz, &u.ex, &u.ey, &u.ez}) v->reserve(objects);
  u.node.reserve(objects), u.object_mesh.reserve(objects), u.aabb.reserve(objects);
  u.local_aabb.reserve(objects), u.world.reserve(objects), u.triangles.reserve(objects);
  u.cluster_begin.reserve(objects + 1), u.cell.reserve(objects), u.touch_begin.reserve(objects + 1);
  d.state.reserve(objects), d.move_stamp.reserve(objects), d.detached.reserve(objects);
  d.side_pos.reserve(objects), d.tree_ref.reserve(objects), d.occluder.reserve(objects);
  d.moved.reserve(objects), d.added.reserve(objects), d.side.reserve(objects);
  d.removed_ids.reserve(objects);
  c.spatial->flat_bvh.slot_of.reserve(objects);
  c.spatial->moving_bvh.slot_of.reserve(objects);
  if (objects > d.context_ids) {
    d.context_ids = objects;
    ++d.layout;
  }
}

ObjectStatus Culler::add_object(const ObjectDesc& desc, ObjectId& id) {
  detail::CullerImpl& c = *impl_;
  detail::CullUnits& u = c.units;
  detail::DynamicState& d = c.dyn;
  if (!detail::finite_matrix(desc.world)) return ObjectStatus::non_finite;
  const OccluderMesh& m = desc.occluder;
  if (m.indices.size() % 3 != 0) return ObjectStatus::invalid_mesh;
  for (const std::uint32_t i : m.indices) {
    if (i >= m.positions.size()) return ObjectStatus::invalid_mesh;
  }
  Aabb local = desc.local_bounds;
  if (!local.empty() && !detail::finite_box(local)) return ObjectStatus::non_finite;
  for (const glm::vec3& p : m.positions) {
    if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) return ObjectStatus::non_finite;
  }
  if (local.empty()) local = aabb_from_points(m.positions);
  if (local.empty()) return ObjectStatus::invalid_mesh;
  if (!detail::maps_finite(local, desc.world)) return ObjectStatus::non_finite;
  const std::uint32_t triangles =
      desc.triangles != 0 ? desc.triangles : static_cast<std::uint32_t>(m.indices.size() / 3);
  std::uint32_t o;
  if (!d.free_ids.empty()) {
    o = d.free_ids.back();
    d.free_ids.pop_back();
  } else {
    if (u.node.size() >= detail::no_index - 2) return ObjectStatus::full;
    o = static_cast<std::uint32_t>(u.node.size());
    u.node.push_back(invalid_node);
    u.object_mesh.push_back(-1);
    u.aabb.emplace_back();
    u.local_aabb.emplace_back();
    u.world.emplace_back(1.0f);
    for (auto* v : {&u.cx, &u.cy, &u.cz}) v->push_back(0.0f);
    for (auto* v : {&u.ex, &u.ey, &u.ez}) v->push_back(-1.0f);
    u.triangles.push_back(0);
    u.cluster_begin.push_back(u.cluster_begin.back());
    u.cell.push_back(detail::no_index);
    u.touch_begin.push_back(u.touch_begin.empty() ? 0u : u.touch_begin.back());
    if (u.touch_begin.size() == 1) u.touch_begin.push_back(0);
    d.state.push_back(detail::DynamicState::free_id);
    d.move_stamp.push_back(0);
    d.detached.push_back(0);
    d.side_pos.push_back(detail::no_index);
    d.tree_ref.push_back(detail::no_index);
    d.occluder.emplace_back();
    for (detail::FlatBvh* t : {&c.spatial->flat_bvh, &c.spatial->moving_bvh}) {
      if (!t->nodes.empty()) t->slot_of.push_back(detail::no_index);
    }
    if (u.node.size() > d.context_ids) {
      // Contexts hold per-id arrays sized for context_ids: they grow at their next cull().
      d.context_ids = std::max(u.node.capacity(), 2 * u.node.size());
      ++d.layout;
    }
  }
  u.node[o] = invalid_node;
  u.object_mesh[o] = -1;
  u.local_aabb[o] = local;
  u.world[o] = desc.world;
  u.triangles[o] = triangles;
  c.total_triangles += triangles;
  u.cell[o] = detail::no_index;
  d.state[o] = detail::DynamicState::live;
  d.tree_ref[o] = detail::no_index;
  d.move_stamp[o] = 0;  // not moved: a BVH build over it puts it in the static tree
  d.occluder[o] = m;
  if (m.positions.size() > d.max_occluder_vertices) {
    d.max_occluder_vertices = m.positions.size();
    ++d.layout;  // the occlusion buffer's vertex scratch must hold it
  }
  d.added.push_back(o);
  d.pending = true;
  id = o;
  return ObjectStatus::ok;
}

ObjectStatus Culler::remove_object(ObjectId id) {
  detail::CullerImpl& c = *impl_;
  detail::DynamicState& d = c.dyn;
  if (id >= d.state.size() || d.state[id] != detail::DynamicState::live) return ObjectStatus::invalid_id;
  d.state[id] = detail::DynamicState::removed;
  d.removed_ids.push_back(id);
  d.pending = true;
  return ObjectStatus::ok;
}

namespace detail {
namespace {

// set_world() and set_worlds(): the matrix checked and the world box computed (transform_finite:
// the same transform() a fresh build applies, so a moved object is culled exactly as a fresh
// build would cull it), the move recorded. A matrix that makes the box non-finite (NaN,
// infinity, float overflow) is refused.
ObjectStatus record_world(CullerImpl& c, ObjectId id, const glm::mat4& world) noexcept {
  DynamicState& d = c.dyn;
  if (id >= d.state.size() || d.state[id] != DynamicState::live) return ObjectStatus::invalid_id;
  Aabb box;
  if (!transform_finite(c.units.local_aabb[id], world, box)) return ObjectStatus::non_finite;
  c.units.world[id] = world;  // one cache line (HugePageAllocator aligns the array to lines)
  const bool first = d.move_stamp[id] != d.updates + 1;
  d.move_stamp[id] = d.updates + 1;               // applied by the next update()
  d.moved.push_back({id, first ? 1u : 0u, box});  // reserved one per id (repeats may grow it)
  d.pending = true;
  return ObjectStatus::ok;
}

}  // namespace
}  // namespace detail

ObjectStatus Culler::set_world(ObjectId id, const glm::mat4& world) {
  return detail::record_world(*impl_, id, world);
}

ObjectStatus Culler::set_worlds(std::span<const ObjectId> ids, std::span<const glm::mat4> worlds) {
  if (ids.size() != worlds.size()) return ObjectStatus::invalid_id;
  detail::CullerImpl& c = *impl_;
  const std::size_t n = c.dyn.state.size();
  constexpr std::size_t ahead = 8;
  ObjectStatus first = ObjectStatus::ok;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    if (k + ahead < ids.size()) {
      const ObjectId p = ids[k + ahead];
      if (p < n) {
        __builtin_prefetch(&c.units.local_aabb[p]);
        __builtin_prefetch(&c.dyn.move_stamp[p], 1);
        __builtin_prefetch(&c.units.world[p], 1);
      }
    }
    const ObjectStatus s = detail::record_world(c, ids[k], worlds[k]);
    if (s != ObjectStatus::ok && first == ObjectStatus::ok) first = s;
  }
  return first;
}

UpdateStats Culler::update() {
  const auto t0 = detail::Clock::now();
  detail::CullerImpl& c = *impl_;
  detail::DynamicState& d = c.dyn;
  UpdateStats st;
  st.sah_ratio = 1.0;
  const bool swap = c.background && c.background->done.load(std::memory_order_acquire);
  if (!d.pending && !swap) {
    st.rebuild_in_flight = c.background != nullptr;
    if (c.config.structure == CullStructure::bvh) {
      st.moving = static_cast<std::uint32_t>(c.spatial->moving_bvh.live() + d.side.size());
    }
    return st;
  }
  ++d.updates;  // the clock of move_stamp: this update applies the stamps set since the last one
  const CullStructure structure = c.config.structure;
  bool refit = false;
  for (const std::uint32_t o : d.removed_ids) {
    if (d.state[o] != detail::DynamicState::removed) continue;
    detail::apply_remove(c, o);
    ++st.removed;
    refit = true;
  }
  d.removed_ids.clear();
  // Moved ids are scattered over per-id arrays larger than the caches: their entries are fetched
  // a few moves ahead. Repeated set_world() calls of one id apply in order (the last one wins).
  constexpr std::size_t ahead = 8;
  const std::size_t moves = d.moved.size();
  for (std::size_t k = 0; k < moves; ++k) {
    if (k + 2 * ahead < moves) detail::prefetch_slot(c, d.moved[k + 2 * ahead].id);
    if (k + ahead < moves) detail::prefetch_move(c, d.moved[k + ahead].id);
    const detail::DynamicState::PendingMove& m = d.moved[k];
    if (d.state[m.id] != detail::DynamicState::live) continue;
    detail::apply_move(c, m.id, m.box);
    st.moved += m.first;
    refit = true;
  }
  d.moved.clear();
  bool need_build = false;
  for (const std::uint32_t o : d.added) {
    if (d.state[o] != detail::DynamicState::live) continue;
    if (!detail::apply_add(c, o)) need_build = true;
    ++st.added;
  }
  d.added.clear();
  d.pending = false;
  if (structure == CullStructure::flat) {
    // The SoA boxes are the whole structure.
  } else if (need_build) {
    detail::rebuild_structure(c);
    st.rebuilt = true;
  } else if (structure == CullStructure::bvh && c.background &&
             c.background->done.load(std::memory_order_acquire)) {
    // The worker's tree replaces both trees, brought up to this update's boxes.
    detail::install_background_rebuild(c);
    st.rebuilt = true;
  } else if (structure == CullStructure::bvh) {
    // Both trees are refit above their changed slots.
    detail::FlatBvh& fb = c.spatial->flat_bvh;
    detail::FlatBvh& mb = c.spatial->moving_bvh;
    if (d.static_changed && !fb.nodes.empty()) d.static_sah = fb.refit();
    d.static_changed = false;
    if (refit && !mb.nodes.empty()) d.bvh_sah = mb.refit();
    const double moving_ratio = d.bvh_built_sah > 0.0 ? d.bvh_sah / d.bvh_built_sah : 1.0;
    const double static_ratio = d.static_built_sah > 0.0 ? d.static_sah / d.static_built_sah : 1.0;
    const std::size_t moving = mb.live() + d.side.size();
    if (static_ratio > bvh_rebuild_factor || fb.dead > std::max<std::size_t>(64, fb.ids.size() / 16)) {
      // The static tree degraded under its movers or lost many removed objects: rebuild both trees
      // into one static tree.
      detail::full_bvh_rebuild(c, st);
    } else if (moving_ratio > bvh_rebuild_factor || d.side.size() > std::max<std::size_t>(64, moving / 8) ||
               mb.dead > std::max<std::size_t>(64, mb.live() / 8)) {
      // Settled objects (added, or stopped moving) go back to the static tree once they are many
      // against both trees (a full rebuild costs every object).
      if (detail::settled_moving(c) > std::max({std::size_t{64}, moving / 2, d.state.size() / 64})) {
        detail::full_bvh_rebuild(c, st);
      } else if (!c.background) {
        detail::rebuild_moving_tree(c);  // (with a full rebuild in flight, its swap takes them)
        st.rebuilt = true;
      }
    }
  } else if (detail::loose_index(structure)) {
    // Objects outside the root's loose box are tested one by one: rebuild over the objects'
    // current bounds once many have wandered out.
    if (d.loose_overflow > std::max<std::size_t>(64, d.state.size() / 16)) {
      detail::rebuild_structure(c);
      st.rebuilt = true;
    }
    std::size_t nodes = 0;
    detail::with_loose_tree(*c.spatial, [&](const auto& tree) { nodes = tree.allocated_nodes(); });
    if (nodes > c.structure_nodes) {
      c.structure_nodes = nodes;
      ++d.layout;  // per-node coherency hints
    }
  } else if (structure != CullStructure::graph) {
    if (d.detached_count > std::max<std::size_t>(64, d.state.size() / 4)) {
      detail::rebuild_structure(c);
      st.rebuilt = true;
    }
  }
  st.rebuild_in_flight = c.background != nullptr;
  if (structure == CullStructure::bvh) {
    st.sah_ratio = std::max(d.bvh_built_sah > 0.0 ? d.bvh_sah / d.bvh_built_sah : 1.0,
                            d.static_built_sah > 0.0 ? d.static_sah / d.static_built_sah : 1.0);
    st.sah_cost = detail::bvh_sah_cost(*c.spatial);
    st.moving = static_cast<std::uint32_t>(c.spatial->moving_bvh.live() + d.side.size());
  }
  st.ms = detail::ms_since(t0);
  return st;
}

bool Culler::is_live(ObjectId id) const noexcept {
  return id < impl_->dyn.state.size() && impl_->dyn.state[id] == detail::DynamicState::live;
}

const glm::mat4& Culler::object_world(ObjectId id) const noexcept {
  return impl_->units.world[id];
}

}  // namespace cullkit
