// KD-tree builder: binned SAH (or spatial median) over reference boxes, straddling references
// go to both children, optional clipping of triangles to the child cells. Sequential depth-first
// build (deterministic by construction), O(N log N) for SAH with a fixed bin count.
#include <cullkit/spatial/build_error.hpp>
#include <cullkit/spatial/kd_tree.hpp>

#include "build_input.hpp"

#include <algorithm>
#include <array>
#include <limits>
#include <string>

namespace cullkit {

namespace {

struct Ref {
  std::uint32_t prim;
  Aabb box;
};

// Exact box of triangle (a, b, c) clipped to `cell` (Sutherland-Hodgman on the 6 slabs), grown
// by a relative epsilon and intersected with the cell. Empty when the triangle misses the cell.
Aabb clipped_box(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c, const Aabb& cell) {
  std::array<glm::vec3, 16> poly{a, b, c};
  std::array<glm::vec3, 16> next{};
  std::size_t n = 3;
  for (int axis = 0; axis < 3 && n > 0; ++axis) {
    for (int side = 0; side < 2 && n > 0; ++side) {
      const float plane = side == 0 ? cell.min[axis] : cell.max[axis];
      auto inside = [&](const glm::vec3& p) { return side == 0 ? p[axis] >= plane : p[axis] <= plane; };
      std::size_t m = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const glm::vec3& p = poly[i];
        const glm::vec3& q = poly[(i + 1) % n];
        const bool pin = inside(p);
        const bool qin = inside(q);
        if (pin) next[m++] = p;
        if (pin != qin && m < next.size()) {
          const float t = (plane - p[axis]) / (q[axis] - p[axis]);
          glm::vec3 x = p + (q - p) * t;
          x[axis] = plane;
          next[m++] = x;
        }
      }
      poly = next;
      n = m;
    }
  }
  Aabb box;
  for (std::size_t i = 0; i < n; ++i) box.expand(poly[i]);
  if (box.empty()) return box;
  const glm::vec3 pad = (cell.max - cell.min) * 1e-5f + glm::vec3(1e-30f);
  box.min = glm::max(box.min - pad, cell.min);
  box.max = glm::min(box.max + pad, cell.max);
  return box;
}

}  // namespace

struct KdBuilder {
  KdTree& tree;
  const KdTreeConfig& cfg;
  const TriangleMeshView* mesh;  // non-null when clipping triangles

  // Shared by both KdTree::build overloads once bounds and ids are filled.
  void build_root() {
    const std::size_t n = tree.ids_.size();
    if (n == 0) return;
    std::vector<Ref> refs(n);
    for (std::size_t i = 0; i < n; ++i) {
      refs[i] = Ref{static_cast<std::uint32_t>(i), tree.bounds_[i]};
      tree.root_box_.expand(tree.bounds_[i]);
    }
    build(std::move(refs), tree.root_box_, 0);
  }

  void leaf(std::uint32_t index, const std::vector<Ref>& refs) {
    if (tree.refs_.size() + refs.size() > max_index_primitives) {
      throw SpatialBuildError("KdTree: more than " + std::to_string(max_index_primitives) + " references");
    }
    KdNode& node = tree.nodes_[index];
    node.first_ref = static_cast<std::uint32_t>(tree.refs_.size());
    node.bits = 3u | (static_cast<std::uint32_t>(refs.size()) << 2);
    for (const Ref& r : refs) tree.refs_.push_back(r.prim);
  }

  void build(std::vector<Ref> refs, const Aabb& cell, std::uint32_t depth) {
    const auto index = static_cast<std::uint32_t>(tree.nodes_.size());
    if (index >= (1u << 30)) throw SpatialBuildError("KdTree: more than 2^30 nodes");
    tree.nodes_.emplace_back();
    Aabb content;
    for (const Ref& r : refs) content.expand(tree.bounds_[r.prim]);
    tree.content_.push_back(content);
    tree.cells_.push_back(cell);
    tree.depth_.push_back(depth);
    const auto n = static_cast<std::uint32_t>(refs.size());
    if (n <= 1 || depth >= cfg.max_depth) {
      leaf(index, refs);
      return;
    }
    int axis = -1;
    float split = 0.0f;
    const glm::vec3 ext = cell.max - cell.min;
    if (cfg.split == KdSplit::median) {
      if (n > cfg.max_leaf_size) {
        axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
        split = 0.5f * (cell.min[axis] + cell.max[axis]);
        if (!(ext[axis] > 0.0f)) axis = -1;
      }
    } else {
      const std::uint32_t k = std::clamp(cfg.bins, 4u, 128u);
      const float area = detail::area(cell);
      const float leaf_cost = cfg.intersection_cost * static_cast<float>(n);
      float best = leaf_cost;
      for (int a = 0; a < 3; ++a) {
        if (!(ext[a] > 0.0f)) continue;
        std::array<std::uint32_t, 129> start{};
        std::array<std::uint32_t, 129> end{};
        const float scale = static_cast<float>(k) / ext[a];
        for (const Ref& r : refs) {
          const auto s = static_cast<std::uint32_t>(
              std::clamp((r.box.min[a] - cell.min[a]) * scale, 0.0f, static_cast<float>(k - 1)));
          const auto e = static_cast<std::uint32_t>(
              std::clamp((r.box.max[a] - cell.min[a]) * scale, 0.0f, static_cast<float>(k - 1)));
          ++start[s];
          ++end[e];
        }
        std::uint32_t left = 0;
        std::uint32_t right = n;
        for (std::uint32_t i = 1; i < k; ++i) {
          left += start[i - 1];
          right -= end[i - 1];
          const float x = cell.min[a] + ext[a] * static_cast<float>(i) / static_cast<float>(k);
          Aabb lc = cell;
          Aabb rc = cell;
          lc.max[a] = x;
          rc.min[a] = x;
          const float cost =
              cfg.traversal_cost +
              cfg.intersection_cost * (area > 0.0f ? (detail::area(lc) * static_cast<float>(left) +
                                                      detail::area(rc) * static_cast<float>(right)) /
                                                         area
                                                   : static_cast<float>(left + right) * 0.5f);
          if (cost < best) {
            best = cost;
            axis = a;
            split = x;
          }
        }
      }
    }
    if (axis < 0) {
      leaf(index, refs);
      return;
    }
    Aabb left_cell = cell;
    Aabb right_cell = cell;
    left_cell.max[axis] = split;
    right_cell.min[axis] = split;
    std::vector<Ref> left;
    std::vector<Ref> right;
    left.reserve(refs.size());
    right.reserve(refs.size());
    for (const Ref& r : refs) {
      const bool to_left = r.box.min[axis] <= split;
      const bool to_right = r.box.max[axis] >= split;
      if (mesh != nullptr && to_left && to_right) {  // split clipping
        const std::size_t t = r.prim;
        const Aabb lb = clipped_box(mesh->vertex(t, 0), mesh->vertex(t, 1), mesh->vertex(t, 2), left_cell);
        const Aabb rb = clipped_box(mesh->vertex(t, 0), mesh->vertex(t, 1), mesh->vertex(t, 2), right_cell);
        if (!lb.empty()) left.push_back({r.prim, lb});
        if (!rb.empty()) right.push_back({r.prim, rb});
        if (lb.empty() && rb.empty()) left.push_back(r);  // rounding: keep it somewhere
        continue;
      }
      if (to_left) {
        Ref c = r;
        c.box.max[axis] = std::min(c.box.max[axis], split);
        left.push_back(c);
      }
      if (to_right) {
        Ref c = r;
        c.box.min[axis] = std::max(c.box.min[axis], split);
        right.push_back(c);
      }
    }
    if (left.size() == refs.size() && right.size() == refs.size()) {  // no progress
      leaf(index, refs);
      return;
    }
    refs.clear();
    refs.shrink_to_fit();
    build(std::move(left), left_cell, depth + 1);
    const auto right_index = static_cast<std::uint32_t>(tree.nodes_.size());
    tree.nodes_[index].split = split;
    tree.nodes_[index].bits = static_cast<std::uint32_t>(axis) | (right_index << 2);
    build(std::move(right), right_cell, depth + 1);
  }
};

KdTree KdTree::build(std::span<const BoxPrimitive> primitives, const KdTreeConfig& config) {
  KdTree tree;
  tree.config_ = config;
  detail::boxes_from("KdTree", primitives, tree.bounds_, tree.ids_);
  KdBuilder{tree, tree.config_, nullptr}.build_root();
  return tree;
}

KdTree KdTree::build(const TriangleMeshView& mesh, const KdTreeConfig& config) {
  KdTree tree;
  tree.config_ = config;
  detail::boxes_from("KdTree", mesh, tree.bounds_, tree.ids_);
  KdBuilder{tree, tree.config_, config.clip_triangles ? &mesh : nullptr}.build_root();
  return tree;
}

IndexStats KdTree::stats() const {
  IndexStats s;
  s.primitives = ids_.size();
  s.nodes = nodes_.size();
  s.references = refs_.size();
  s.references_per_primitive =
      ids_.empty() ? 0.0 : static_cast<double>(refs_.size()) / static_cast<double>(ids_.size());
  const double root = nodes_.empty() ? 0.0 : detail::area(cells_[0]);
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    s.max_depth = std::max<std::size_t>(s.max_depth, depth_[i]);
    const double rel = root > 0.0 ? detail::area(cells_[i]) / root : 1.0;
    if (nodes_[i].leaf()) {
      ++s.leaves;
      s.sah_cost += rel * config_.intersection_cost * nodes_[i].payload();
    } else {
      s.sah_cost += rel * config_.traversal_cost;
    }
  }
  s.bytes = nodes_.capacity() * sizeof(KdNode) +
            (content_.capacity() + cells_.capacity() + bounds_.capacity()) * sizeof(Aabb) +
            (depth_.capacity() + refs_.capacity() + ids_.capacity()) * sizeof(std::uint32_t);
  return s;
}

}  // namespace cullkit
