// Scene graph updates. Invariant parent < child makes the world-transform pass a forward walk and
// the bounds refit a backward one; incremental updates only visit dirty subtrees and ancestors.
#include <cullkit/scene/scene_graph.hpp>

#include <glm/geometric.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace cullkit {

namespace {

// Advances a graph's structure revision; a graph refilled after being moved from (no counter)
// gets a counter of its own again, so it stays observable.
void structure_changed(SharedRevision& revision) {
  if (!revision.observe()) revision = SharedRevision();
  revision.bump();
}

constexpr std::uint8_t kClean = 0, kPending = 1, kRecomputed = 2, kAncestor = 3;

/// Relative padding for merged volumes so that rounding never leaves a child poking out.
constexpr float kPad = 4e-6f;

/// Half extents of `box` projected on orthonormal frame `axes` (exact enclosure in that frame).
glm::vec3 extents_in_frame(const Obb& box, const glm::mat3& axes) noexcept {
  glm::vec3 e;
  for (int k = 0; k < 3; ++k) {
    const glm::vec3 a = axes[k];
    e[k] = std::abs(glm::dot(a, box.axes[0])) * box.half_extents.x +
           std::abs(glm::dot(a, box.axes[1])) * box.half_extents.y +
           std::abs(glm::dot(a, box.axes[2])) * box.half_extents.z;
  }
  return e;
}

/// Accumulates the extent of several OBBs in one candidate frame.
struct FrameFit {
  glm::mat3 axes{1.0f};
  glm::vec3 lo{std::numeric_limits<float>::infinity()};
  glm::vec3 hi{-std::numeric_limits<float>::infinity()};

  void add(const Obb& box) noexcept {
    const glm::vec3 e = extents_in_frame(box, axes);
    const glm::vec3 c(glm::dot(axes[0], box.center), glm::dot(axes[1], box.center),
                      glm::dot(axes[2], box.center));
    lo = glm::min(lo, c - e);
    hi = glm::max(hi, c + e);
  }
  [[nodiscard]] float volume() const noexcept {
    const glm::vec3 s = hi - lo;
    return s.x * s.y * s.z;
  }
  [[nodiscard]] Obb box() const noexcept {
    Obb o;
    o.axes = axes;
    const glm::vec3 mid = (lo + hi) * 0.5f;
    o.center = axes * mid;
    const glm::vec3 half = (hi - lo) * 0.5f;
    o.half_extents = half * (1.0f + kPad) + glm::vec3(kPad * glm::length(o.center));
    return o;
  }
};

}  // namespace

std::int32_t SceneGraph::add_mesh_bounds(const BoundingVolumes& local_bounds) {
  if (mesh_bounds_.size() >= static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
    throw std::length_error("SceneGraph: too many meshes");
  }
  mesh_bounds_.push_back(local_bounds);
  return static_cast<std::int32_t>(mesh_bounds_.size() - 1);
}

void SceneGraph::set_mesh_bounds(std::int32_t mesh, const BoundingVolumes& local_bounds) {
  if (mesh < 0 || static_cast<std::size_t>(mesh) >= mesh_bounds_.size()) {
    throw std::out_of_range("SceneGraph::set_mesh_bounds: mesh " + std::to_string(mesh) + " does not exist");
  }
  mesh_bounds_[static_cast<std::size_t>(mesh)] = local_bounds;
  structure_changed(structure_revision_);
  for (NodeId n = 0; n < size(); ++n) {
    if (mesh_[n] == mesh) mark_dirty(n);
  }
}

NodeId SceneGraph::add_node(NodeId parent, std::string_view name, const LocalTransform& local,
                            std::int32_t mesh) {
  if (parent != invalid_node && parent >= size()) {
    throw std::out_of_range("SceneGraph::add_node: parent " + std::to_string(parent) + " does not exist (" +
                            std::to_string(size()) + " nodes)");
  }
  if (mesh != no_mesh && (mesh < 0 || static_cast<std::size_t>(mesh) >= mesh_bounds_.size())) {
    throw std::out_of_range("SceneGraph::add_node: mesh " + std::to_string(mesh) + " is not registered");
  }
  if (size() >= static_cast<std::size_t>(invalid_node) - 1)
    throw std::length_error("SceneGraph: too many nodes");
  const auto id = static_cast<NodeId>(size());
  parent_.push_back(parent);
  first_child_.push_back(invalid_node);
  last_child_.push_back(invalid_node);
  next_sibling_.push_back(invalid_node);
  if (parent != invalid_node) {
    if (last_child_[parent] == invalid_node) {
      first_child_[parent] = id;
    } else {
      next_sibling_[last_child_[parent]] = id;
    }
    last_child_[parent] = id;
  }
  if (name.empty()) {
    name_index_.push_back(0);
  } else {
    name_index_.push_back(static_cast<std::uint32_t>(names_.size()));
    names_.emplace_back(name);
  }
  mesh_.push_back(mesh);
  local_.push_back(local);
  world_.emplace_back(1.0f);
  own_bounds_.emplace_back();
  subtree_bounds_.emplace_back();
  dirty_.push_back(kClean);
  mark_dirty(id);
  structure_changed(structure_revision_);
  // The parent's subtree grows: it is an ancestor of the new node, refitted by update().
  return id;
}

void SceneGraph::set_mesh(NodeId node, std::int32_t mesh) {
  if (node >= size()) {
    throw std::out_of_range("SceneGraph::set_mesh: node " + std::to_string(node) + " does not exist");
  }
  if (mesh != no_mesh && (mesh < 0 || static_cast<std::size_t>(mesh) >= mesh_bounds_.size())) {
    throw std::out_of_range("SceneGraph::set_mesh: mesh " + std::to_string(mesh) + " is not registered");
  }
  mesh_[node] = mesh;
  mark_dirty(node);
  structure_changed(structure_revision_);
}

void SceneGraph::reserve(std::size_t n) {
  parent_.reserve(n);
  first_child_.reserve(n);
  last_child_.reserve(n);
  next_sibling_.reserve(n);
  name_index_.reserve(n);
  mesh_.reserve(n);
  local_.reserve(n);
  world_.reserve(n);
  own_bounds_.reserve(n);
  subtree_bounds_.reserve(n);
  dirty_.reserve(n);
}

void SceneGraph::set_local(NodeId node, const LocalTransform& local) {
  if (node >= size()) {
    throw std::out_of_range("SceneGraph::set_local: node " + std::to_string(node) + " does not exist");
  }
  local_[node] = local;
  mark_dirty(node);
}

void SceneGraph::mark_dirty(NodeId n) {
  if (dirty_[n] != kClean) return;
  dirty_[n] = kPending;
  dirty_list_.push_back(n);
}

void SceneGraph::recompute_node(NodeId n) {
  const glm::mat4 local = local_[n].to_matrix();
  const NodeId p = parent_[n];
  world_[n] = p == invalid_node ? local : world_[p] * local;
  own_bounds_[n] = mesh_[n] == no_mesh
                       ? BoundingVolumes{}
                       : transform(mesh_bounds_[static_cast<std::size_t>(mesh_[n])], world_[n]);
}

void SceneGraph::refit_node(NodeId n) {
  const BoundingVolumes& own = own_bounds_[n];
  BoundingVolumes& out = subtree_bounds_[n];
  const NodeId first = first_child_[n];
  if (first == invalid_node) {
    out = own;
    return;
  }
  // Pass 1 over the inputs (own volumes + each child's subtree volumes): the AABB, the box of the
  // input spheres, the world-axes box of the input OBBs, and the largest input OBB (a candidate
  // frame for pass 2).
  Aabb aabb, sphere_box, obb_box;
  std::size_t inputs = 0;
  const BoundingVolumes* single = nullptr;
  const Obb* largest = nullptr;
  float largest_volume = -1.0f;
  auto gather = [&](const BoundingVolumes& b) {
    if (b.empty()) return;
    ++inputs;
    single = &b;
    aabb.expand(b.aabb);
    if (!b.sphere.empty()) {
      sphere_box.expand(b.sphere.center - b.sphere.radius);
      sphere_box.expand(b.sphere.center + b.sphere.radius);
    }
    if (!b.obb.empty()) {
      const glm::vec3 h = b.obb.half_extents;
      const glm::mat3& u = b.obb.axes;
      const glm::vec3 e = glm::abs(u[0]) * h.x + glm::abs(u[1]) * h.y + glm::abs(u[2]) * h.z;
      obb_box.expand(b.obb.center - e);
      obb_box.expand(b.obb.center + e);
      const float v = h.x * h.y * h.z;
      if (v > largest_volume) {
        largest_volume = v;
        largest = &b.obb;
      }
    }
  };
  gather(own);
  for (NodeId c = first; c != invalid_node; c = next_sibling_[c]) gather(subtree_bounds_[c]);
  if (inputs <= 1) {
    out = inputs == 0 ? BoundingVolumes{} : *single;
    return;
  }
  out.aabb = aabb;

  // Pass 2. Sphere: centred on the box of the input spheres, radius reaching the farthest input
  // sphere; not minimal (a sphere of spheres costs a Welzl run) but enclosing and O(k).
  // OBB: a tight OBB of all child corners (obb_from_points) is far too slow for per-frame refits,
  // so the box is the exact enclosure of the inputs in the best of three frames: the world axes
  // (from pass 1), the largest input OBB's axes and the node's own OBB axes.
  const glm::vec3 centre = sphere_box.center();
  float radius = 0.0f;
  std::array<FrameFit, 2> fits;
  std::size_t frames = 0;
  if (largest != nullptr) fits[frames++].axes = largest->axes;
  if (!own.obb.empty() && largest != &own.obb) fits[frames++].axes = own.obb.axes;
  auto reach = [&](const BoundingVolumes& b) {
    if (b.empty()) return;
    if (!b.sphere.empty()) radius = std::max(radius, glm::length(b.sphere.center - centre) + b.sphere.radius);
    if (!b.obb.empty()) {
      for (std::size_t f = 0; f < frames; ++f) fits[f].add(b.obb);
    }
  };
  reach(own);
  for (NodeId c = first; c != invalid_node; c = next_sibling_[c]) reach(subtree_bounds_[c]);
  out.sphere.center = centre;
  out.sphere.radius = radius * (1.0f + kPad) + kPad * glm::length(centre);

  FrameFit world_fit;
  world_fit.lo = obb_box.min;
  world_fit.hi = obb_box.max;
  const FrameFit* best = &world_fit;
  for (std::size_t f = 0; f < frames; ++f) {
    if (fits[f].volume() < best->volume()) best = &fits[f];
  }
  out.obb = best->box();
}

void SceneGraph::update() {
  if (dirty_list_.empty()) {
    last_update_count_ = 0;
    last_refit_count_ = 0;
    return;
  }
  // Many dirty nodes (e.g. right after building): the plain sweeps are cheaper than bookkeeping.
  if (dirty_list_.size() * 8 > size()) {
    update_all();
    return;
  }
  std::sort(dirty_list_.begin(), dirty_list_.end());
  refit_list_.clear();
  // 1+2. World transforms and own bounds: pre-order walk of each dirty subtree. Ascending ids visit
  // ancestors first, so a dirty node inside an already walked subtree is skipped.
  for (const NodeId root : dirty_list_) {
    if (dirty_[root] == kRecomputed) continue;
    NodeId x = root;
    for (;;) {
      recompute_node(x);
      dirty_[x] = kRecomputed;
      refit_list_.push_back(x);
      if (first_child_[x] != invalid_node) {
        x = first_child_[x];
        continue;
      }
      while (x != root && next_sibling_[x] == invalid_node) x = parent_[x];
      if (x == root) break;
      x = next_sibling_[x];
    }
  }
  last_update_count_ = refit_list_.size();
  // 3. Ancestors of the walked subtrees; stop where another walk already covers the path.
  for (const NodeId root : dirty_list_) {
    for (NodeId p = parent_[root]; p != invalid_node && dirty_[p] == kClean; p = parent_[p]) {
      dirty_[p] = kAncestor;
      refit_list_.push_back(p);
    }
  }
  // Children before parents: descending ids.
  std::sort(refit_list_.begin(), refit_list_.end(), [](NodeId a, NodeId b) { return a > b; });
  for (const NodeId n : refit_list_) {
    refit_node(n);
    dirty_[n] = kClean;
  }
  last_refit_count_ = refit_list_.size();
  dirty_list_.clear();
}

void SceneGraph::update_all() {
  const auto n = static_cast<NodeId>(size());
  for (NodeId i = 0; i < n; ++i) recompute_node(i);
  for (NodeId i = n; i-- > 0;) refit_node(i);
  for (const NodeId d : dirty_list_) dirty_[d] = kClean;
  dirty_list_.clear();
  last_update_count_ = n;
  last_refit_count_ = n;
}

NodeId SceneGraph::first_dirty_node() const noexcept {
  return dirty_list_.empty() ? invalid_node : dirty_list_.front();
}

std::size_t SceneGraph::capacity_bytes() const noexcept {
  std::size_t bytes = 0;
  const auto add = [&](const auto& v) { bytes += v.capacity() * sizeof(v[0]); };
  add(parent_), add(first_child_), add(last_child_), add(next_sibling_), add(name_index_), add(names_);
  add(mesh_), add(local_), add(world_), add(own_bounds_), add(subtree_bounds_), add(mesh_bounds_);
  add(dirty_), add(dirty_list_), add(refit_list_);
  for (const std::string& n : names_) bytes += n.capacity() > 15 ? n.capacity() : 0;
  return bytes;
}

std::size_t SceneGraph::depth() const noexcept {
  // Depth of a node is 1 + its parent's; parents come first, so one forward pass suffices. This
  // allocates; it is a statistics query, not a per-frame one.
  std::vector<std::uint32_t> d(size(), 0);
  std::uint32_t deepest = 0;
  for (std::size_t i = 0; i < size(); ++i) {
    if (parent_[i] != invalid_node) d[i] = d[parent_[i]] + 1;
    deepest = std::max(deepest, d[i]);
  }
  return deepest;
}

}  // namespace cullkit
