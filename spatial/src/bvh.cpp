// Binned-SAH BVH builder, refit and statistics. Determinism across thread counts: every node of
// the subtree over reference range [b, e) is written to a slot computed from the range alone
// (a binary tree over n references has at most 2n - 1 nodes), partitions are sequential and
// bin reductions use only min/max and integer sums, so TBB's scheduling cannot change the tree.
// A final sequential pass compacts the slots into preorder.
#include <cullkit/spatial/bvh.hpp>

#include "build_input.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace cullkit {

namespace {

constexpr std::uint32_t max_bins = 64;
constexpr std::uint32_t parallel_bin_threshold = 1u << 16;
constexpr std::uint32_t parallel_split_threshold = 1u << 12;

struct Bin {
  Aabb box;
  std::uint32_t count{0};
};

struct Binning {
  Aabb node_box;
  Aabb centroid_box;
};

struct TmpNode {
  Aabb box;
  std::uint32_t begin{0}, end{0};
  std::uint32_t left{0}, right{0};
  bool leaf{false};
};

struct Builder {
  const BvhConfig& cfg;
  const std::vector<Aabb>& boxes;
  std::vector<glm::vec3> centroids;
  std::vector<std::uint32_t> refs;
  std::vector<TmpNode> tmp;

  Builder(const BvhConfig& c, const std::vector<Aabb>& b) : cfg(c), boxes(b) {
    const std::size_t n = boxes.size();
    centroids.resize(n);
    refs.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      centroids[i] = boxes[i].center();
      refs[i] = static_cast<std::uint32_t>(i);
    }
    tmp.resize(n == 0 ? 0 : 2 * n - 1);
  }

  Binning bounds_of(std::uint32_t b, std::uint32_t e) const {
    auto body = [&](const tbb::blocked_range<std::uint32_t>& r, Binning acc) {
      for (std::uint32_t i = r.begin(); i < r.end(); ++i) {
        acc.node_box.expand(boxes[refs[i]]);
        acc.centroid_box.expand(centroids[refs[i]]);
      }
      return acc;
    };
    if (e - b < parallel_bin_threshold) return body(tbb::blocked_range<std::uint32_t>(b, e), Binning{});
    return tbb::parallel_reduce(tbb::blocked_range<std::uint32_t>(b, e, 8192), Binning{}, body,
                                [](Binning x, const Binning& y) {
                                  x.node_box.expand(y.node_box);
                                  x.centroid_box.expand(y.centroid_box);
                                  return x;
                                });
  }

  using Bins = std::array<std::array<Bin, max_bins>, 3>;

  Bins bin(std::uint32_t b, std::uint32_t e, const Aabb& cb, std::uint32_t k) const {
    glm::vec3 scale(0.0f);
    for (int a = 0; a < 3; ++a) {
      const float ext = cb.max[a] - cb.min[a];
      scale[a] = ext > 0.0f ? static_cast<float>(k) / ext : 0.0f;
    }
    auto body = [&](const tbb::blocked_range<std::uint32_t>& r, Bins acc) {
      for (std::uint32_t i = r.begin(); i < r.end(); ++i) {
        const std::uint32_t p = refs[i];
        for (int a = 0; a < 3; ++a) {
          const auto slot =
              std::min(k - 1, static_cast<std::uint32_t>((centroids[p][a] - cb.min[a]) * scale[a]));
          acc[a][slot].box.expand(boxes[p]);
          ++acc[a][slot].count;
        }
      }
      return acc;
    };
    if (e - b < parallel_bin_threshold) return body(tbb::blocked_range<std::uint32_t>(b, e), Bins{});
    return tbb::parallel_reduce(tbb::blocked_range<std::uint32_t>(b, e, 8192), Bins{}, body,
                                [k](Bins x, const Bins& y) {
                                  for (int a = 0; a < 3; ++a) {
                                    for (std::uint32_t s = 0; s < k; ++s) {
                                      x[a][s].box.expand(y[a][s].box);
                                      x[a][s].count += y[a][s].count;
                                    }
                                  }
                                  return x;
                                });
  }

  void make_leaf(std::uint32_t slot, const Aabb& box, std::uint32_t b, std::uint32_t e) {
    TmpNode& t = tmp[slot];
    t.box = box;
    t.begin = b;
    t.end = e;
    t.leaf = true;
  }

  void build(std::uint32_t b, std::uint32_t e, std::uint32_t slot, std::uint32_t depth) {
    const std::uint32_t n = e - b;
    const Binning bounds = bounds_of(b, e);
    if (n == 1 || depth >= cfg.max_depth) {
      make_leaf(slot, bounds.node_box, b, e);
      return;
    }
    const Aabb& cb = bounds.centroid_box;
    const std::uint32_t k = std::clamp(cfg.bins, 4u, max_bins);
    int best_axis = -1;
    std::uint32_t best_split = 0;
    float best_cost = std::numeric_limits<float>::infinity();
    const bool splittable = cb.max.x > cb.min.x || cb.max.y > cb.min.y || cb.max.z > cb.min.z;
    if (splittable) {
      const Bins bins = bin(b, e, cb, k);
      for (int a = 0; a < 3; ++a) {
        if (!(cb.max[a] > cb.min[a])) continue;
        std::array<float, max_bins> left_cost{};
        Aabb acc;
        std::uint32_t count = 0;
        for (std::uint32_t s = 0; s + 1 < k; ++s) {
          acc.expand(bins[a][s].box);
          count += bins[a][s].count;
          left_cost[s] = detail::area(acc) * static_cast<float>(count);
        }
        acc = Aabb{};
        count = 0;
        for (std::uint32_t s = k - 1; s >= 1; --s) {
          acc.expand(bins[a][s].box);
          count += bins[a][s].count;
          const std::uint32_t left_count = n - count;
          if (left_count == 0 || count == 0) continue;
          const float cost = left_cost[s - 1] + detail::area(acc) * static_cast<float>(count);
          if (cost < best_cost) {
            best_cost = cost;
            best_axis = a;
            best_split = s;
          }
        }
      }
    }
    const float node_area = detail::area(bounds.node_box);
    const float leaf_cost = cfg.intersection_cost * static_cast<float>(n);
    const float split_cost =
        best_axis < 0
            ? std::numeric_limits<float>::infinity()
            : cfg.traversal_cost + cfg.intersection_cost * (node_area > 0.0f ? best_cost / node_area
                                                                             : 0.5f * static_cast<float>(n));
    if (n <= cfg.max_leaf_size && leaf_cost <= split_cost) {
      make_leaf(slot, bounds.node_box, b, e);
      return;
    }
    std::uint32_t m = b;
    if (best_axis >= 0) {
      const int a = best_axis;
      const float scale = static_cast<float>(k) / (cb.max[a] - cb.min[a]);
      const float lo = cb.min[a];
      auto it = std::partition(refs.begin() + b, refs.begin() + e, [&](std::uint32_t p) {
        return std::min(k - 1, static_cast<std::uint32_t>((centroids[p][a] - lo) * scale)) < best_split;
      });
      m = static_cast<std::uint32_t>(it - refs.begin());
    }
    if (m == b || m == e) m = b + n / 2;  // all centroids coincide: object median by position
    TmpNode& t = tmp[slot];
    t.box = bounds.node_box;
    t.begin = b;
    t.end = e;
    t.leaf = false;
    t.left = slot + 1;
    t.right = slot + 2 * (m - b);
    auto left = [&] { build(b, m, t.left, depth + 1); };
    auto right = [&] { build(m, e, t.right, depth + 1); };
    if (n >= parallel_split_threshold) {
      tbb::parallel_invoke(left, right);
    } else {
      left();
      right();
    }
  }
};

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
void BasicBvh<Volume>::build_from(std::vector<Aabb> boxes, std::vector<PrimitiveId> ids) {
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
  Builder builder(config_, boxes);
  builder.build(0, static_cast<std::uint32_t>(n), 0, 0);
  // Compact the slots into preorder: left child follows its parent, right child is patched.
  nodes_.reserve(2 * n);
  ranges_.reserve(2 * n);
  parent_.reserve(2 * n);
  struct Item {
    std::uint32_t slot;
    std::uint32_t patch;  // node whose right child this is (or none)
    std::uint32_t parent;
  };
  constexpr std::uint32_t none = 0xffffffffu;
  std::vector<Item> stack;
  stack.push_back({0u, none, none});
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    const TmpNode& t = builder.tmp[it.slot];
    const auto index = static_cast<std::uint32_t>(nodes_.size());
    if (it.patch != none) nodes_[it.patch].first = index;
    BvhNode node;
    node.box = t.box;
    if (t.leaf) {
      node.first = t.begin;
      node.count = t.end - t.begin;
    }
    nodes_.push_back(node);
    ranges_.push_back({t.begin, t.end});
    parent_.push_back(it.parent);
    if (!t.leaf) {
      stack.push_back({t.right, index, index});
      stack.push_back({t.left, none, index});
    }
  }
  ids_.resize(n);
  bounds_.resize(n);
  input_of_slot_ = builder.refs;
  slot_of_input_.resize(n);
  for (std::size_t s = 0; s < n; ++s) {
    ids_[s] = ids[input_of_slot_[s]];
    bounds_[s] = boxes[input_of_slot_[s]];
    slot_of_input_[input_of_slot_[s]] = static_cast<std::uint32_t>(s);
  }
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
  std::vector<Aabb> boxes;
  std::vector<PrimitiveId> ids;
  detail::boxes_from("Bvh", primitives, boxes, ids);
  BasicBvh bvh;
  bvh.config_ = clamped(config);
  bvh.build_from(std::move(boxes), std::move(ids));
  return bvh;
}

template <class Volume>
BasicBvh<Volume> BasicBvh<Volume>::build(std::span<const SpherePrimitive> primitives,
                                         const BvhConfig& config) {
  std::vector<Aabb> boxes;
  std::vector<PrimitiveId> ids;
  detail::boxes_from("Bvh", primitives, boxes, ids);
  BasicBvh bvh;
  bvh.config_ = clamped(config);
  bvh.build_from(std::move(boxes), std::move(ids));
  return bvh;
}

template <class Volume>
BasicBvh<Volume> BasicBvh<Volume>::build(const TriangleMeshView& mesh, const BvhConfig& config) {
  std::vector<Aabb> boxes;
  std::vector<PrimitiveId> ids;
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
  std::vector<Aabb> boxes(n);
  std::vector<PrimitiveId> ids(n);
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
