// KD-tree builder: binned SAH (or spatial median) over reference boxes, straddling references
// go to both children, optional clipping of triangles to the child cells; references that cover
// the whole cell along the split axis stay resident at the inner node.
//
// Parallel and deterministic: nodes with at least parallel_split_threshold references split
// into two TBB tasks (tbb::parallel_invoke), each building its subtree into a chunk of its own;
// smaller subtrees build sequentially into flat preorder arrays. A final sequential pass
// concatenates the chunks in preorder. Bins are integer sums (parallel_reduce at big nodes) and
// boxes only take min/max, and the split choice reads nothing but the node's own references, so
// the node arrays are byte-identical for any thread count.
#include <cullkit/scene/clip_polygon.hpp>
#include <cullkit/spatial/build_error.hpp>
#include <cullkit/spatial/kd_tree.hpp>

#include "build_input.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <bit>
#include <limits>
#include <memory>
#include <span>
#include <string>

namespace cullkit {

namespace {

constexpr std::size_t parallel_split_threshold = 1u << 12;
constexpr std::size_t parallel_bin_threshold = 1u << 15;

struct Ref {
  std::uint32_t prim;
  Aabb box;
};

// Exact box of triangle (a, b, c) clipped to `cell` (cullkit::clip_convex_polygon on the 6 slab
// planes), grown by a relative epsilon and intersected with the cell. Empty when the triangle
// misses the cell. Crossing points are interpolated along the polygon's edges with t from the
// split coordinate alone and that coordinate set to the plane exactly, as the trees have always
// been built (so the trees stay byte-identical); the padding keeps the box conservative for
// either direction of interpolation.
Aabb clipped_box(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c, const Aabb& cell) {
  std::array<glm::vec3, 16> poly{a, b, c};  // a triangle clipped by 6 planes has at most 9 vertices
  std::array<glm::vec3, 16> next{};
  std::size_t n = 3;
  for (int axis = 0; axis < 3 && n > 0; ++axis) {
    for (int side = 0; side < 2 && n > 0; ++side) {
      const float plane = side == 0 ? cell.min[axis] : cell.max[axis];
      // Inside: p[axis] >= plane (min side) or <= plane (max side); exact as a float difference.
      auto distance = [&](const glm::vec3& p) { return side == 0 ? p[axis] - plane : plane - p[axis]; };
      auto cut = [&](const glm::vec3& p, const glm::vec3& q, float, float) {
        const float t = (plane - p[axis]) / (q[axis] - p[axis]);
        glm::vec3 x = p + (q - p) * t;
        x[axis] = plane;
        return x;
      };
      n = clip_convex_polygon(std::span<const glm::vec3>(poly.data(), n), std::span<glm::vec3>(next),
                              distance, HalfSpace{}, cut);
      if (n == clip_overflow) n = 0;  // unreachable (at most 9 of 16); an empty box is then safe
      poly = next;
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

// A subtree in preorder with local indices (rebased when chunks are concatenated).
struct KdParts {
  std::vector<KdNode> nodes;
  std::vector<Aabb> content;
  std::vector<Aabb> cells;
  std::vector<std::uint32_t> depth;
  std::vector<std::uint32_t> refs;
  std::vector<std::uint32_t> resident_first;  // per node, into `resident`
  std::vector<std::uint32_t> resident;
};

// Either a flat subtree (parts holds it, no children) or one inner node (parts holds that node
// and its resident references) over two child chunks built by separate tasks.
struct KdChunk {
  KdParts parts;
  std::unique_ptr<KdChunk> left;
  std::unique_ptr<KdChunk> right;
};

using Bins = std::array<std::array<std::uint32_t, 129>, 6>;  // start/end counts per axis

struct Split {
  int axis{-1};
  float at{0.0f};
};

struct Partition {
  std::vector<Ref> left;
  std::vector<Ref> right;
  std::vector<std::uint32_t> resident;
};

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
    std::unique_ptr<KdChunk> root = build_chunk(std::move(refs), tree.root_box_, 0);
    append(*root);
    tree.resident_first_.push_back(static_cast<std::uint32_t>(tree.resident_.size()));
  }

  Bins bin(const std::vector<Ref>& refs, const Aabb& cell, std::uint32_t k) const {
    glm::vec3 scale(0.0f);
    for (int a = 0; a < 3; ++a) {
      const float ext = cell.max[a] - cell.min[a];
      scale[a] = ext > 0.0f ? static_cast<float>(k) / ext : 0.0f;
    }
    const float last = static_cast<float>(k - 1);
    auto body = [&](const tbb::blocked_range<std::size_t>& r, Bins acc) {
      for (std::size_t i = r.begin(); i < r.end(); ++i) {
        const Aabb& b = refs[i].box;
        for (int a = 0; a < 3; ++a) {
          ++acc[2 * a]
               [static_cast<std::uint32_t>(std::clamp((b.min[a] - cell.min[a]) * scale[a], 0.0f, last))];
          ++acc[2 * a + 1]
               [static_cast<std::uint32_t>(std::clamp((b.max[a] - cell.min[a]) * scale[a], 0.0f, last))];
        }
      }
      return acc;
    };
    if (refs.size() < parallel_bin_threshold)
      return body(tbb::blocked_range<std::size_t>(0, refs.size()), Bins{});
    return tbb::parallel_reduce(tbb::blocked_range<std::size_t>(0, refs.size(), 8192), Bins{}, body,
                                [](Bins x, const Bins& y) {
                                  for (std::size_t a = 0; a < x.size(); ++a) {
                                    for (std::size_t s = 0; s < x[a].size(); ++s) x[a][s] += y[a][s];
                                  }
                                  return x;
                                });
  }

  Split choose(const std::vector<Ref>& refs, const Aabb& cell, std::uint32_t depth) const {
    Split best_split;
    const auto n = static_cast<std::uint32_t>(refs.size());
    if (n <= 1 || depth >= cfg.max_depth) return best_split;
    const glm::vec3 ext = cell.max - cell.min;
    if (cfg.split == KdSplit::median) {
      if (n > cfg.max_leaf_size) {
        const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
        if (ext[axis] > 0.0f) best_split = Split{axis, 0.5f * (cell.min[axis] + cell.max[axis])};
      }
      return best_split;
    }
    const std::uint32_t k = std::clamp(cfg.bins, 4u, 128u);
    const float area = detail::area(cell);
    // Leaf cost of m references: tests of whole groups of leaf_group (4-wide blocks cost as
    // much for one reference as for four).
    const std::uint32_t group = std::clamp(cfg.leaf_group, 1u, 16u);
    auto tests = [group](std::uint32_t m) { return static_cast<float>((m + group - 1) / group); };
    float best = cfg.intersection_cost * tests(n);  // leaf cost
    const Bins bins = bin(refs, cell, k);
    for (int a = 0; a < 3; ++a) {
      if (!(ext[a] > 0.0f)) continue;
      const auto& start = bins[static_cast<std::size_t>(2 * a)];
      const auto& end = bins[static_cast<std::size_t>(2 * a + 1)];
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
            cfg.intersection_cost *
                (area > 0.0f ? (detail::area(lc) * tests(left) + detail::area(rc) * tests(right)) / area
                             : (tests(left) + tests(right)) * 0.5f);
        if (cost < best) {
          best = cost;
          best_split = Split{a, x};
        }
      }
    }
    return best_split;
  }

  // Sends each reference to the children it touches; references covering the whole cell along
  // the split axis would land in both children over their whole extent, so they stay resident
  // at this node instead (children then neither reference them nor include them in their
  // content boxes: a scene-sized ground no longer defeats pruning).
  void fill_side(const std::vector<Ref>& refs, const Aabb& cell, const Split& s, bool left_side,
                 std::vector<Ref>& out, std::vector<std::uint32_t>* resident) const {
    const int axis = s.axis;
    Aabb child = cell;
    (left_side ? child.max : child.min)[axis] = s.at;
    // Exact reservation (a counting pass is cheaper than touching twice the memory: page faults
    // of fresh allocations serialise the build threads).
    auto covers_cell = [&](const Ref& r) {
      return r.box.min[axis] <= cell.min[axis] && r.box.max[axis] >= cell.max[axis];
    };
    auto touches_side = [&](const Ref& r) {
      return left_side ? r.box.min[axis] <= s.at : r.box.max[axis] >= s.at;
    };
    std::size_t count = 0;
    for (const Ref& r : refs) count += !covers_cell(r) && touches_side(r) ? 1 : 0;
    out.reserve(count);
    for (const Ref& r : refs) {
      if (covers_cell(r)) {
        if (resident != nullptr) resident->push_back(r.prim);
        continue;
      }
      if (!touches_side(r)) continue;
      const bool straddles = r.box.min[axis] <= s.at && r.box.max[axis] >= s.at;
      if (mesh != nullptr && straddles) {  // split clipping
        const std::size_t t = r.prim;
        const Aabb cb = clipped_box(mesh->vertex(t, 0), mesh->vertex(t, 1), mesh->vertex(t, 2), child);
        if (!cb.empty()) {
          out.push_back({r.prim, cb});
        } else if (left_side) {  // rounding: keep it somewhere (left when both clips are empty)
          Aabb right_cell = cell;
          right_cell.min[axis] = s.at;
          if (clipped_box(mesh->vertex(t, 0), mesh->vertex(t, 1), mesh->vertex(t, 2), right_cell).empty()) {
            out.push_back(r);
          }
        }
        continue;
      }
      Ref c = r;
      if (left_side) {
        c.box.max[axis] = std::min(c.box.max[axis], s.at);
      } else {
        c.box.min[axis] = std::max(c.box.min[axis], s.at);
      }
      out.push_back(c);
    }
  }

  Partition partition(const std::vector<Ref>& refs, const Aabb& cell, const Split& s) const {
    Partition p;
    auto left = [&] { fill_side(refs, cell, s, true, p.left, &p.resident); };
    auto right = [&] { fill_side(refs, cell, s, false, p.right, nullptr); };
    if (refs.size() >= parallel_bin_threshold) {
      tbb::parallel_invoke(left, right);
    } else {
      left();
      right();
    }
    return p;
  }

  static std::uint32_t open_node(KdParts& out, const std::vector<Ref>& refs, const Aabb& cell,
                                 std::uint32_t depth, const KdTree& tree) {
    const auto index = static_cast<std::uint32_t>(out.nodes.size());
    out.nodes.emplace_back();
    Aabb content;
    for (const Ref& r : refs) content.expand(tree.bounds_[r.prim]);
    out.content.push_back(content);
    out.cells.push_back(cell);
    out.depth.push_back(depth);
    out.resident_first.push_back(static_cast<std::uint32_t>(out.resident.size()));
    return index;
  }

  static void make_leaf(KdParts& out, std::uint32_t index, const std::vector<Ref>& refs) {
    KdNode& node = out.nodes[index];
    node.first_ref = static_cast<std::uint32_t>(out.refs.size());
    node.bits = 3u | (static_cast<std::uint32_t>(refs.size()) << 2);
    for (const Ref& r : refs) out.refs.push_back(r.prim);
  }

  static bool no_progress(const Partition& p, std::size_t n) {
    return p.left.size() + p.resident.size() == n && p.right.size() + p.resident.size() == n;
  }

  // Splits node `index` when a plane makes progress: sets its split plane and axis (the right
  // child index is the caller's), appends its resident references, and gives the partition and
  // the child cells. False: the node stays a leaf (the caller makes it one).
  bool try_split(KdParts& out, std::uint32_t index, const std::vector<Ref>& refs, const Aabb& cell,
                 std::uint32_t depth, Partition& p, Aabb& left_cell, Aabb& right_cell) const {
    const Split s = choose(refs, cell, depth);
    if (s.axis < 0) return false;
    p = partition(refs, cell, s);
    if (no_progress(p, refs.size())) return false;
    out.resident.insert(out.resident.end(), p.resident.begin(), p.resident.end());
    out.nodes[index].split = s.at;
    out.nodes[index].bits = static_cast<std::uint32_t>(s.axis);
    left_cell = cell;
    right_cell = cell;
    left_cell.max[s.axis] = s.at;
    right_cell.min[s.axis] = s.at;
    return true;
  }

  // Sequential depth-first build of a whole subtree into flat preorder arrays.
  void build_flat(KdParts& out, std::vector<Ref> refs, const Aabb& cell, std::uint32_t depth) const {
    const std::uint32_t index = open_node(out, refs, cell, depth, tree);
    Partition p;
    Aabb left_cell, right_cell;
    if (!try_split(out, index, refs, cell, depth, p, left_cell, right_cell))
      return make_leaf(out, index, refs);
    refs.clear();
    refs.shrink_to_fit();
    build_flat(out, std::move(p.left), left_cell, depth + 1);
    out.nodes[index].bits |= static_cast<std::uint32_t>(out.nodes.size()) << 2;  // right child
    build_flat(out, std::move(p.right), right_cell, depth + 1);
  }

  // Big subtrees: one node here, both children as parallel tasks (append() sets the right child).
  std::unique_ptr<KdChunk> build_chunk(std::vector<Ref> refs, const Aabb& cell, std::uint32_t depth) const {
    auto chunk = std::make_unique<KdChunk>();
    if (refs.size() < parallel_split_threshold) {
      build_flat(chunk->parts, std::move(refs), cell, depth);
      return chunk;
    }
    KdParts& out = chunk->parts;
    const std::uint32_t index = open_node(out, refs, cell, depth, tree);
    Partition p;
    Aabb left_cell, right_cell;
    if (!try_split(out, index, refs, cell, depth, p, left_cell, right_cell)) {
      make_leaf(out, index, refs);
      return chunk;
    }
    refs.clear();
    refs.shrink_to_fit();
    tbb::parallel_invoke([&] { chunk->left = build_chunk(std::move(p.left), left_cell, depth + 1); },
                         [&] { chunk->right = build_chunk(std::move(p.right), right_cell, depth + 1); });
    return chunk;
  }

  // Concatenates a chunk in preorder, rebasing child, reference and resident indices.
  void append(KdChunk& chunk) {
    const KdParts& p = chunk.parts;
    const std::size_t node_base = tree.nodes_.size();
    const std::size_t ref_base = tree.refs_.size();
    const std::size_t res_base = tree.resident_.size();
    if (node_base + p.nodes.size() > (1u << 30)) throw SpatialBuildError("KdTree: more than 2^30 nodes");
    if (ref_base + res_base + p.refs.size() + p.resident.size() > max_index_primitives) {
      throw SpatialBuildError("KdTree: more than " + std::to_string(max_index_primitives) + " references");
    }
    for (KdNode node : p.nodes) {
      if (node.leaf()) {
        node.first_ref += static_cast<std::uint32_t>(ref_base);
      } else if (chunk.left == nullptr) {
        node.bits = node.axis() | ((node.payload() + static_cast<std::uint32_t>(node_base)) << 2);
      }
      tree.nodes_.push_back(node);
    }
    tree.content_.insert(tree.content_.end(), p.content.begin(), p.content.end());
    tree.cells_.insert(tree.cells_.end(), p.cells.begin(), p.cells.end());
    tree.depth_.insert(tree.depth_.end(), p.depth.begin(), p.depth.end());
    tree.refs_.insert(tree.refs_.end(), p.refs.begin(), p.refs.end());
    for (std::uint32_t f : p.resident_first)
      tree.resident_first_.push_back(f + static_cast<std::uint32_t>(res_base));
    tree.resident_.insert(tree.resident_.end(), p.resident.begin(), p.resident.end());
    chunk.parts = KdParts{};  // free as we go: peak memory stays near one copy of the tree
    if (chunk.left == nullptr) return;
    append(*chunk.left);
    chunk.left.reset();
    const auto right_index = static_cast<std::uint32_t>(tree.nodes_.size());
    tree.nodes_[node_base].bits = tree.nodes_[node_base].axis() | (right_index << 2);
    append(*chunk.right);
    chunk.right.reset();
  }
};

std::uint32_t KdTree::resolved_depth(std::uint32_t requested, std::size_t n) noexcept {
  const std::uint32_t automatic = 4u + static_cast<std::uint32_t>(std::bit_width(n));
  return std::min(requested != 0 ? requested : automatic, depth_limit);
}

KdTree KdTree::build(std::span<const BoxPrimitive> primitives, const KdTreeConfig& config) {
  KdTree tree;
  tree.config_ = config;
  detail::boxes_from("KdTree", primitives, tree.bounds_, tree.ids_);
  tree.config_.max_depth = resolved_depth(config.max_depth, tree.ids_.size());
  KdBuilder{tree, tree.config_, nullptr}.build_root();
  return tree;
}

KdTree KdTree::build(const TriangleMeshView& mesh, const KdTreeConfig& config) {
  KdTree tree;
  tree.config_ = config;
  detail::boxes_from("KdTree", mesh, tree.bounds_, tree.ids_);
  tree.config_.max_depth = resolved_depth(config.max_depth, tree.ids_.size());
  KdBuilder{tree, tree.config_, config.clip_triangles ? &mesh : nullptr}.build_root();
  return tree;
}

IndexStats KdTree::stats() const {
  IndexStats s;
  s.primitives = ids_.size();
  s.nodes = nodes_.size();
  s.references = refs_.size() + resident_.size();
  s.references_per_primitive =
      ids_.empty() ? 0.0 : static_cast<double>(s.references) / static_cast<double>(ids_.size());
  const double root = nodes_.empty() ? 0.0 : detail::area(cells_[0]);
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    s.max_depth = std::max<std::size_t>(s.max_depth, depth_[i]);
    const double rel = root > 0.0 ? detail::area(cells_[i]) / root : 1.0;
    if (nodes_[i].leaf()) {
      ++s.leaves;
      const std::uint32_t group = std::clamp(config_.leaf_group, 1u, 16u);
      s.sah_cost += rel * config_.intersection_cost * ((nodes_[i].payload() + group - 1) / group);
    } else {
      s.sah_cost += rel * (config_.traversal_cost +
                           config_.intersection_cost *
                               static_cast<double>(resident_first_[i + 1] - resident_first_[i]));
    }
  }
  s.bytes = nodes_.capacity() * sizeof(KdNode) +
            (content_.capacity() + cells_.capacity() + bounds_.capacity()) * sizeof(Aabb) +
            (depth_.capacity() + refs_.capacity() + ids_.capacity() + resident_first_.capacity() +
             resident_.capacity()) *
                sizeof(std::uint32_t);
  return s;
}

}  // namespace cullkit
