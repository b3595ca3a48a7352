// BVH build entry points, refit, update and statistics. The tree itself comes from the binned-SAH
// builder (bvh_binned_sah_build.cpp); build_from() lays it out in preorder and the primitives in
// leaf order, and derives the sphere / OBB volumes.
#include <cullkit/spatial/bvh.hpp>

#include "build_input.hpp"
#include "bvh_binned_sah_build.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace cullkit {

namespace {

Sphere sphere_of_range(const Aabb& node_box, std::span<const Aabb> prims) {
  const glm::vec3 c = node_box.center();
  float r2 = 0.0f;
  for (const Aabb& p : prims) {
    const glm::vec3 far = glm::max(glm::abs(p.min - c), glm::abs(p.max - c));
    r2 = std::max(r2, glm::dot(far, far));
  }
  // Pad so the float sphere still encloses every corner after rounding.
  const float r = std::sqrt(r2) * (1.0f + 4e-7f) + 1e-30f;
  return Sphere{c, r};
}

// Exact box of `points` in the frame `axes` (orthonormal columns), padded for rounding.
Obb fit_in_frame(std::span<const glm::vec3> points, const glm::mat3& axes) {
  const glm::mat3 to_local = glm::transpose(axes);
  glm::vec3 lo(std::numeric_limits<float>::infinity());
  glm::vec3 hi(-std::numeric_limits<float>::infinity());
  float scale = 0.0f;
  for (const glm::vec3& p : points) {
    const glm::vec3 l = to_local * p;
    lo = glm::min(lo, l);
    hi = glm::max(hi, l);
    scale = std::max(scale, std::max(std::abs(p.x), std::max(std::abs(p.y), std::abs(p.z))));
  }
  Obb o;
  o.axes = axes;
  o.center = axes * ((lo + hi) * 0.5f);
  // Rounding of the two rotations is below a few ulp of the largest coordinate.
  o.half_extents = (hi - lo) * 0.5f + glm::vec3(scale * 8.0f * std::numeric_limits<float>::epsilon());
  return o;
}

float volume_of(const Obb& o) {
  return o.half_extents.x * o.half_extents.y * o.half_extents.z;
}

// Candidate frames: the world axes and 45-degree turns about each axis (diagonal clusters).
const std::array<glm::mat3, 4>& candidate_frames() {
  static const std::array<glm::mat3, 4> frames = [] {
    const float c = std::sqrt(0.5f);
    std::array<glm::mat3, 4> f{};
    f[0] = glm::mat3(1.0f);
    f[1] = glm::mat3(glm::vec3(1, 0, 0), glm::vec3(0, c, c), glm::vec3(0, -c, c));
    f[2] = glm::mat3(glm::vec3(c, 0, -c), glm::vec3(0, 1, 0), glm::vec3(c, 0, c));
    f[3] = glm::mat3(glm::vec3(c, c, 0), glm::vec3(-c, c, 0), glm::vec3(0, 0, 1));
    return f;
  }();
  return frames;
}

// Smallest-volume fit among the candidate frames plus `extra` frames (the children's axes).
Obb best_fit(std::span<const glm::vec3> points, std::span<const glm::mat3> extra) {
  Obb best = fit_in_frame(points, candidate_frames()[0]);
  for (std::size_t i = 1; i < candidate_frames().size(); ++i) {
    const Obb o = fit_in_frame(points, candidate_frames()[i]);
    if (volume_of(o) < volume_of(best)) best = o;
  }
  for (const glm::mat3& axes : extra) {
    const Obb o = fit_in_frame(points, axes);
    if (volume_of(o) < volume_of(best)) best = o;
  }
  return best;
}

Obb obb_of_boxes(std::span<const Aabb> prims) {
  std::vector<glm::vec3> pts;
  pts.reserve(prims.size() * 8);
  for (const Aabb& p : prims) {
    for (const glm::vec3& c : corners(p)) pts.push_back(c);
  }
  return best_fit(pts, {});
}

Obb obb_of_children(const Obb& a, const Obb& b) {
  std::array<glm::vec3, 16> pts;
  const auto ca = corners(a);
  const auto cb = corners(b);
  std::copy(ca.begin(), ca.end(), pts.begin());
  std::copy(cb.begin(), cb.end(), pts.begin() + 8);
  const std::array<glm::mat3, 2> extra = {a.axes, b.axes};
  return best_fit(pts, extra);
}

}  // namespace

template <class Volume>
void BasicBvh<Volume>::build_from(Array<Aabb> boxes, Array<PrimitiveId> ids) {
  nodes_.clear();
  ranges_.clear();
  volumes_.clear();
  ids_.clear();
  bounds_.clear();
  input_of_slot_.clear();
  slot_of_input_.clear();
  parent_.clear();
  built_sah_ = 0.0;
  const std::size_t n = boxes.size();
  if (n == 0) return;
  const detail::BinnedSahBuild tree(boxes, config_);
  const std::uint32_t count = tree.node_count();
  nodes_.resize(count);
  ranges_.resize(count);
  parent_.resize(count);
  constexpr std::uint32_t none = 0xffffffffu;
  tree.for_each_preorder([&](std::uint32_t index, const BvhNode& node, std::uint32_t begin, std::uint32_t end,
                             std::uint32_t parent, std::uint32_t right_of) {
    nodes_[index] = node;
    ranges_[index] = {begin, end};
    parent_[index] = parent;
    if (right_of != none) nodes_[right_of].first = index;
  });
  const std::span<const detail::BuildPrim> prims = tree.leaf_prims();
  ids_.resize(n);
  bounds_ = std::move(boxes);  // the builder has its own copy; reusing the memory saves a fresh array
  input_of_slot_.resize(n);
  slot_of_input_.resize(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1u << 14),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t s = r.begin(); s < r.end(); ++s) {
                        const detail::BuildPrim& p = prims[s];
                        ids_[s] = ids[p.index];
                        bounds_[s].min = glm::vec3(p.lo[0], p.lo[1], p.lo[2]);
                        bounds_[s].max = glm::vec3(p.hi[0], p.hi[1], p.hi[2]);
                        input_of_slot_[s] = p.index;
                        slot_of_input_[p.index] = static_cast<std::uint32_t>(s);
                      }
                    });
  compute_volumes();
  built_sah_ = sah_cost();
}

template <class Volume>
void BasicBvh<Volume>::compute_volumes() {
  if constexpr (std::is_same_v<Volume, Sphere>) {
    volumes_.resize(nodes_.size());
    tbb::parallel_for(std::size_t{0}, nodes_.size(), [&](std::size_t i) {
      const Range r = ranges_[i];
      volumes_[i] =
          sphere_of_range(nodes_[i].box, std::span<const Aabb>(bounds_).subspan(r.begin, r.end - r.begin));
    });
  } else if constexpr (std::is_same_v<Volume, Obb>) {
    volumes_.resize(nodes_.size());
    tbb::parallel_for(std::size_t{0}, nodes_.size(), [&](std::size_t i) {
      if (nodes_[i].count > 0) {
        const BvhNode& node = nodes_[i];
        volumes_[i] = obb_of_boxes(std::span<const Aabb>(bounds_).subspan(node.first, node.count));
      }
    });
    for (std::size_t i = nodes_.size(); i-- > 0;) {
      if (nodes_[i].count == 0) {
        volumes_[i] = obb_of_children(volumes_[i + 1], volumes_[nodes_[i].first]);
      }
    }
  }
}

namespace {
// `config` with max_depth clamped to the depth every traversal stack holds.
BvhConfig clamped(BvhConfig config) noexcept {
  config.max_depth = std::min(config.max_depth, BasicBvh<Aabb>::depth_limit);
  return config;
}
}  // namespace

template <class Volume>
BasicBvh<Volume> BasicBvh<Volume>::build(std::span<const BoxPrimitive> primitives, const BvhConfig& config) {
  Array<Aabb> boxes;
  Array<PrimitiveId> ids;
  detail::boxes_from("Bvh", primitives, boxes, ids);
  BasicBvh bvh;
  bvh.config_ = clamped(config);
  bvh.build_from(std::move(boxes), std::move(ids));
  return bvh;
}

template <class Volume>
BasicBvh<Volume> BasicBvh<Volume>::build(std::span<const SpherePrimitive> primitives,
                                         const BvhConfig& config) {
  Array<Aabb> boxes;
  Array<PrimitiveId> ids;
  detail::boxes_from("Bvh", primitives, boxes, ids);
  BasicBvh bvh;
  bvh.config_ = clamped(config);
  bvh.build_from(std::move(boxes), std::move(ids));
  return bvh;
}

template <class Volume>
BasicBvh<Volume> BasicBvh<Volume>::build(const TriangleMeshView& mesh, const BvhConfig& config) {
  Array<Aabb> boxes;
  Array<PrimitiveId> ids;
  detail::boxes_from("Bvh", mesh, boxes, ids);
  BasicBvh bvh;
  bvh.config_ = clamped(config);
  bvh.build_from(std::move(boxes), std::move(ids));
  return bvh;
}

template <class Volume>
bool BasicBvh<Volume>::refit(std::span<const Aabb> bounds_by_input_index) {
  if (bounds_by_input_index.size() != ids_.size()) return false;
  for (const Aabb& b : bounds_by_input_index) {
    if (!is_valid_bounds(b)) return false;
  }
  for (std::size_t s = 0; s < bounds_.size(); ++s) bounds_[s] = bounds_by_input_index[input_of_slot_[s]];
  for (std::size_t i = nodes_.size(); i-- > 0;) {
    BvhNode& node = nodes_[i];
    if (node.count > 0) {
      Aabb box;
      for (std::uint32_t p = node.first; p < node.first + node.count; ++p) box.expand(bounds_[p]);
      node.box = box;
    } else {
      node.box = merge(nodes_[i + 1].box, nodes_[node.first].box);
    }
  }
  compute_volumes();
  return true;
}

template <class Volume>
BvhUpdate BasicBvh<Volume>::update(std::span<const Aabb> bounds_by_input_index) {
  if (!refit(bounds_by_input_index)) return BvhUpdate::refitted;
  if (sah_cost() > static_cast<double>(config_.rebuild_threshold) * built_sah_) {
    rebuild();
    return BvhUpdate::rebuilt;
  }
  return BvhUpdate::refitted;
}

template <class Volume>
void BasicBvh<Volume>::rebuild() {
  const std::size_t n = ids_.size();
  Array<Aabb> boxes(n);
  Array<PrimitiveId> ids(n);
  for (std::size_t s = 0; s < n; ++s) {
    boxes[input_of_slot_[s]] = bounds_[s];
    ids[input_of_slot_[s]] = ids_[s];
  }
  build_from(std::move(boxes), std::move(ids));
}

template <class Volume>
double BasicBvh<Volume>::sah_cost() const {
  if (nodes_.empty()) return 0.0;
  const double root = detail::area(nodes_[0].box);
  double cost = 0.0;
  for (const BvhNode& node : nodes_) {
    const double rel = root > 0.0 ? detail::area(node.box) / root : 1.0;
    cost += rel * (node.count > 0 ? config_.intersection_cost * static_cast<double>(node.count)
                                  : config_.traversal_cost);
  }
  return cost;
}

template <class Volume>
IndexStats BasicBvh<Volume>::stats() const {
  IndexStats s;
  s.primitives = ids_.size();
  s.nodes = nodes_.size();
  s.references = ids_.size();
  s.references_per_primitive = ids_.empty() ? 0.0 : 1.0;
  std::vector<std::uint32_t> depth(nodes_.size(), 0);
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (parent_[i] != 0xffffffffu) depth[i] = depth[parent_[i]] + 1;
    s.max_depth = std::max<std::size_t>(s.max_depth, depth[i]);
    if (nodes_[i].count > 0) ++s.leaves;
  }
  s.bytes =
      nodes_.capacity() * sizeof(BvhNode) + ranges_.capacity() * sizeof(Range) +
      volumes_.capacity() * sizeof(Volume) + ids_.capacity() * sizeof(PrimitiveId) +
      bounds_.capacity() * sizeof(Aabb) +
      (input_of_slot_.capacity() + slot_of_input_.capacity() + parent_.capacity()) * sizeof(std::uint32_t);
  s.sah_cost = sah_cost();
  return s;
}

template class BasicBvh<Aabb>;
template class BasicBvh<Sphere>;
template class BasicBvh<Obb>;

}  // namespace cullkit
