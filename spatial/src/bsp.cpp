// BSP builder: per node, evaluate candidate planes (triangle planes or object-separating planes
// from evenly spaced sample primitives, plus the three axis planes through the centre of the
// sample centres; deterministic), keep the cheapest by split_weight * straddling +
// balance_weight * |front - back|, recurse. Straddling primitives that span at least half of the
// node's content along the plane normal stay resident at the node (like coplanar ones); the
// others are referenced on both sides. Each subtree gets a reference budget (its share of
// max_reference_factor x primitives, in proportion to its references), so splitting stops
// locally where straddling piles up instead of wherever a global counter happens to run out.
//
// Parallel and deterministic: big nodes evaluate their candidates with tbb::parallel_for (one
// cost slot each, the minimum taken in candidate order) and split into two TBB tasks, each
// building a chunk of its own; a final sequential pass concatenates the chunks in preorder, so
// the node arrays are byte-identical for any thread count.
#include <cullkit/spatial/bsp.hpp>
#include <cullkit/spatial/build_error.hpp>

#include "bsp_build_common.hpp"
#include "bsp_fragment_builder.hpp"
#include "build_input.hpp"

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <string>

namespace cullkit {

namespace {

constexpr std::size_t parallel_split_threshold = 1u << 11;
constexpr std::size_t parallel_candidate_threshold = 1u << 13;

enum class Side : std::uint8_t { front, back, on, straddle };

// A subtree in preorder with local indices (rebased when chunks are concatenated).
struct BspParts {
  std::vector<BspNode> nodes;
  std::vector<Aabb> content;
  std::vector<std::uint32_t> depth;
  std::vector<std::uint32_t> refs;
  std::vector<std::uint32_t> resident_straddlers;  // build-input indices, for Bsp::straddled()
};

// Either a flat subtree (no children) or one inner node over two child chunks built by
// separate tasks.
struct BspChunk {
  BspParts parts;
  std::unique_ptr<BspChunk> front;
  std::unique_ptr<BspChunk> back;
};

struct BspPartition {
  std::vector<std::uint32_t> front, back, own;  // own: coplanar then resident straddlers
  std::size_t resident_straddlers{0};
};

}  // namespace

struct BspBuilder {
  Bsp& bsp;
  const BspConfig& cfg;
  const TriangleMeshView* mesh;  // geometry BSP when set
  float eps{0.0f};

  // Shared by both Bsp::build overloads once bounds and ids are filled: the whole tree from
  // every primitive, planes relative to the centre of all bounds (better float precision).
  void build_root() {
    bsp.ref_count_.assign(bsp.ids_.size(), 0u);
    bsp.straddled_.assign(bsp.ids_.size(), 0u);
    if (bsp.ids_.empty()) return;
    Aabb all;
    for (const Aabb& b : bsp.bounds_) all.expand(b);
    bsp.origin_ = all.center();
    const float diagonal = glm::length(all.max - all.min);
    if (mesh != nullptr) eps = cfg.coplanar_epsilon * diagonal;
    // Touching counts as one side only; rays within rounding of a plane and parallel to it go
    // both ways (see trace): a few float spacings of the scene's coordinates, at least eps.
    const float coordinate = std::max(glm::length(all.min), glm::length(all.max));
    bsp.plane_slack_ = std::max(eps, 8.0f * std::numeric_limits<float>::epsilon() * (coordinate + diagonal));
    std::vector<std::uint32_t> refs(bsp.ids_.size());
    for (std::size_t i = 0; i < refs.size(); ++i) refs[i] = static_cast<std::uint32_t>(i);
    const double budget =
        std::max(1.0, static_cast<double>(cfg.max_reference_factor)) * static_cast<double>(refs.size());
    std::unique_ptr<BspChunk> root = build_chunk(std::move(refs), static_cast<std::size_t>(budget), 0);
    append(*root);
    for (std::uint32_t p : bsp.refs_) ++bsp.ref_count_[p];
    for (std::size_t p = 0; p < bsp.ids_.size(); ++p) bsp.straddled_[p] = bsp.ref_count_[p] > 1 ? 1u : 0u;
    for (std::uint32_t p : resident_straddlers_) bsp.straddled_[p] = 1u;
    resident_straddlers_.clear();
  }

  std::vector<std::uint32_t> resident_straddlers_{};  // gathered by append()

  struct Classified {
    Side side;
    float extent;  // extent of the primitive along the plane normal
  };

  Classified classify(std::uint32_t p, const Plane& pl) const noexcept {
    if (mesh != nullptr) {
      float lo = std::numeric_limits<float>::infinity();
      float hi = -std::numeric_limits<float>::infinity();
      for (int k = 0; k < 3; ++k) {
        const float d = pl.distance(mesh->vertex(p, k) - bsp.origin_);
        lo = std::min(lo, d);
        hi = std::max(hi, d);
      }
      if (lo >= -eps && hi <= eps) return {Side::on, hi - lo};
      if (lo >= 0.0f) return {Side::front, hi - lo};
      if (hi <= 0.0f) return {Side::back, hi - lo};
      return {Side::straddle, hi - lo};
    }
    const Aabb& b = bsp.bounds_[p];
    const float dc = pl.distance(b.center() - bsp.origin_);
    const float r = glm::dot(glm::abs(pl.normal), b.half_extents());
    if (dc - r >= 0.0f) return {Side::front, 2.0f * r};
    if (dc + r <= 0.0f) return {Side::back, 2.0f * r};
    return {Side::straddle, 2.0f * r};
  }

  void candidate_planes(const std::vector<std::uint32_t>& refs, std::vector<Plane>& out) const {
    out.clear();
    const std::size_t n = refs.size();
    const std::size_t samples = std::min<std::size_t>(cfg.candidates, n);
    std::vector<glm::vec3> centres;
    centres.reserve(samples);
    for (std::size_t s = 0; s < samples; ++s) {
      const std::uint32_t p = refs[(s * n) / samples];
      centres.push_back(bsp.bounds_[p].center() - bsp.origin_);
      if (mesh != nullptr) {
        const glm::vec3 a = mesh->vertex(p, 0) - bsp.origin_;
        const glm::vec3 nrm =
            glm::cross(mesh->vertex(p, 1) - mesh->vertex(p, 0), mesh->vertex(p, 2) - mesh->vertex(p, 0));
        const float len = glm::length(nrm);
        if (!(len > 0.0f) || !std::isfinite(len)) continue;  // degenerate triangle: no plane
        const glm::vec3 u = nrm / len;
        out.push_back(Plane{u, -glm::dot(u, a)});
      } else {
        // Faces of the sample box (axis planes) and the bisector towards another sample.
        Aabb b = bsp.bounds_[p];
        b.min -= bsp.origin_;
        b.max -= bsp.origin_;
        const int axis = static_cast<int>(s % 3);
        glm::vec3 nrm(0.0f);
        nrm[axis] = 1.0f;
        out.push_back(Plane{nrm, -b.max[axis]});
        out.push_back(Plane{nrm, -b.min[axis]});
        const std::uint32_t q = refs[((s * n) / samples + n / 2) % n];
        const glm::vec3 qc = bsp.bounds_[q].center() - bsp.origin_;
        const glm::vec3 d = qc - b.center();
        const float len = glm::length(d);
        if (len > 0.0f && std::isfinite(len)) {
          const glm::vec3 u = d / len;
          const glm::vec3 mid = 0.5f * (qc + b.center());
          out.push_back(Plane{u, -glm::dot(u, mid)});
        }
      }
    }
    detail::append_median_axis_planes(centres, out);
  }

  // Cheapest candidate (first in candidate order among equal costs); false when none progresses.
  bool choose(const std::vector<std::uint32_t>& refs, Plane& best_plane,
              std::array<std::size_t, 4>& best_counts) const {
    std::vector<Plane> planes;
    candidate_planes(refs, planes);
    return detail::choose_cheapest_plane(
        planes, refs.size(), cfg, parallel_candidate_threshold,
        [&](std::size_t c, std::array<std::size_t, 4>& counts) {
          for (std::uint32_t p : refs) ++counts[static_cast<int>(classify(p, planes[c]).side)];
          return true;
        },
        best_plane, best_counts);
  }

  // counts: front, back, on, straddling (from choose(); reservations, upper bounds).
  BspPartition partition(const std::vector<std::uint32_t>& refs, const Plane& pl, const Aabb& content,
                         const std::array<std::size_t, 4>& counts) const {
    BspPartition out;
    out.front.reserve(counts[0] + counts[3]);
    out.back.reserve(counts[1] + counts[3]);
    out.own.reserve(counts[2] + counts[3]);
    // Half of the node's extent along the normal: straddlers at least that long stay here.
    const float keep = glm::dot(glm::abs(pl.normal), content.half_extents());
    std::vector<std::uint32_t> resident;
    resident.reserve(counts[3]);
    for (std::uint32_t p : refs) {
      const Classified c = classify(p, pl);
      switch (c.side) {
        case Side::front:
          out.front.push_back(p);
          break;
        case Side::back:
          out.back.push_back(p);
          break;
        case Side::on:
          out.own.push_back(p);
          break;
        case Side::straddle:
          if (c.extent >= keep) {
            resident.push_back(p);
          } else {
            out.front.push_back(p);
            out.back.push_back(p);
          }
          break;
      }
    }
    out.resident_straddlers = resident.size();
    out.own.insert(out.own.end(), resident.begin(), resident.end());
    return out;
  }

  static std::uint32_t open_node(BspParts& out, const std::vector<std::uint32_t>& refs, std::uint32_t depth,
                                 const Bsp& bsp) {
    const auto index = static_cast<std::uint32_t>(out.nodes.size());
    out.nodes.emplace_back();
    Aabb content;
    for (std::uint32_t p : refs) content.expand(bsp.bounds_[p]);
    out.content.push_back(content);
    out.depth.push_back(depth);
    return index;
  }

  static void store(BspParts& out, std::uint32_t index, const std::vector<std::uint32_t>& refs) {
    out.nodes[index].first = static_cast<std::uint32_t>(out.refs.size());
    out.nodes[index].count = static_cast<std::uint32_t>(refs.size());
    out.refs.insert(out.refs.end(), refs.begin(), refs.end());
  }

  // Splits this node when a candidate progresses and the subtree's budget holds the result;
  // fills the partition and the children's budgets.
  bool try_split(const std::vector<std::uint32_t>& refs, std::size_t budget, std::uint32_t depth,
                 const Aabb& content, Plane& plane, BspPartition& part, std::size_t& front_budget,
                 std::size_t& back_budget) const {
    const std::size_t n = refs.size();
    if (n <= cfg.max_leaf_size || depth >= cfg.max_depth) return false;
    std::array<std::size_t, 4> counts{};
    if (!choose(refs, plane, counts)) return false;
    part = partition(refs, plane, content, counts);
    const std::size_t children = part.front.size() + part.back.size();
    if (part.own.size() + children > budget) return false;
    const std::size_t spare = budget - part.own.size();
    front_budget = children == 0 ? 0
                                 : static_cast<std::size_t>(static_cast<double>(spare) *
                                                            static_cast<double>(part.front.size()) /
                                                            static_cast<double>(children));
    front_budget = std::clamp(front_budget, part.front.size(), spare - part.back.size());
    back_budget = spare - front_budget;
    return true;
  }

  void mark_resident(BspParts& out, const BspPartition& part) const {
    out.resident_straddlers.insert(out.resident_straddlers.end(),
                                   part.own.end() - static_cast<std::ptrdiff_t>(part.resident_straddlers),
                                   part.own.end());
  }

  // Sequential depth-first build of a whole subtree (front child = next node).
  void build_flat(BspParts& out, std::vector<std::uint32_t> refs, std::size_t budget,
                  std::uint32_t depth) const {
    const std::uint32_t index = open_node(out, refs, depth, bsp);
    Plane plane;
    BspPartition part;
    std::size_t fb = 0, bb = 0;
    if (!try_split(refs, budget, depth, out.content[index], plane, part, fb, bb))
      return store(out, index, refs);
    refs.clear();
    refs.shrink_to_fit();
    store(out, index, part.own);
    mark_resident(out, part);
    out.nodes[index].plane = plane;
    out.nodes[index].front = index + 1;
    build_flat(out, std::move(part.front), fb, depth + 1);
    out.nodes[index].back = static_cast<std::uint32_t>(out.nodes.size());
    build_flat(out, std::move(part.back), bb, depth + 1);
  }

  std::unique_ptr<BspChunk> build_chunk(std::vector<std::uint32_t> refs, std::size_t budget,
                                        std::uint32_t depth) const {
    auto chunk = std::make_unique<BspChunk>();
    if (refs.size() < parallel_split_threshold) {
      build_flat(chunk->parts, std::move(refs), budget, depth);
      return chunk;
    }
    BspParts& out = chunk->parts;
    const std::uint32_t index = open_node(out, refs, depth, bsp);
    Plane plane;
    BspPartition part;
    std::size_t fb = 0, bb = 0;
    if (!try_split(refs, budget, depth, out.content[index], plane, part, fb, bb)) {
      store(out, index, refs);
      return chunk;
    }
    refs.clear();
    refs.shrink_to_fit();
    store(out, index, part.own);
    mark_resident(out, part);
    out.nodes[index].plane = plane;
    tbb::parallel_invoke([&] { chunk->front = build_chunk(std::move(part.front), fb, depth + 1); },
                         [&] { chunk->back = build_chunk(std::move(part.back), bb, depth + 1); });
    return chunk;
  }

  // Concatenates a chunk in preorder (BspChunkStitch), with its references and resident
  // straddlers.
  void append(BspChunk& chunk) {
    BspChunkStitch::append(
        bsp, chunk, "references", [](const BspParts& p) { return p.refs.size(); },
        [&](const BspParts& p) {
          bsp.refs_.insert(bsp.refs_.end(), p.refs.begin(), p.refs.end());
          resident_straddlers_.insert(resident_straddlers_.end(), p.resident_straddlers.begin(),
                                      p.resident_straddlers.end());
        });
  }
};

Bsp Bsp::build(std::span<const BoxPrimitive> primitives, const BspConfig& config) {
  Bsp bsp;
  bsp.config_ = config;
  bsp.config_.max_depth = std::min(config.max_depth, depth_limit);
  detail::boxes_from("Bsp", primitives, bsp.bounds_, bsp.ids_);
  BspBuilder{bsp, bsp.config_, nullptr}.build_root();
  return bsp;
}

Bsp Bsp::build(const TriangleMeshView& mesh, const BspConfig& config) {
  Bsp bsp;
  bsp.config_ = config;
  bsp.config_.max_depth = std::min(config.max_depth, depth_limit);
  detail::boxes_from("Bsp", mesh, bsp.bounds_, bsp.ids_);
  if (config.split_triangles) {
    BspFragmentBuilder::build(bsp, mesh);
    return bsp;
  }
  BspBuilder{bsp, bsp.config_, &mesh}.build_root();
  return bsp;
}

NodeIndex Bsp::locate(const glm::vec3& p) const noexcept {
  if (nodes_.empty()) return BspNode::none;
  std::uint32_t n = 0;
  const glm::vec3 local = p - origin_;
  while (!nodes_[n].leaf()) n = nodes_[n].plane.distance(local) >= 0.0f ? nodes_[n].front : nodes_[n].back;
  return n;
}

IndexStats Bsp::stats() const {
  IndexStats s;
  s.primitives = ids_.size();
  s.nodes = nodes_.size();
  s.references = refs_.size();
  s.references_per_primitive =
      ids_.empty() ? 0.0 : static_cast<double>(refs_.size()) / static_cast<double>(ids_.size());
  const double root = nodes_.empty() ? 0.0 : detail::area(content_[0]);
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    s.max_depth = std::max<std::size_t>(s.max_depth, depth_[i]);
    const double rel = root > 0.0 ? detail::area(content_[i]) / root : 1.0;
    if (nodes_[i].leaf()) ++s.leaves;
    s.sah_cost += rel * ((nodes_[i].leaf() ? 0.0 : 1.0) + static_cast<double>(nodes_[i].count));
  }
  s.bytes = nodes_.capacity() * sizeof(BspNode) + (content_.capacity() + bounds_.capacity()) * sizeof(Aabb) +
            (depth_.capacity() + refs_.capacity() + ref_count_.capacity() + ids_.capacity()) *
                sizeof(std::uint32_t) +
            fragments_.capacity() * sizeof(BspFragment) + straddled_.capacity() + leaf_order_.capacity() +
            source_planes_.capacity() * sizeof(Plane);
  return s;
}

}  // namespace cullkit
