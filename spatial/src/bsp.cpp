// BSP builder: per node, evaluate `candidates` planes (triangle planes or object-separating
// planes from evenly spaced sample primitives, deterministic), keep the cheapest by
// split_weight * straddling + balance_weight * |front - back|, recurse. Sequential depth-first.
#include <cullkit/spatial/bsp.hpp>
#include <cullkit/spatial/build_error.hpp>

#include "build_input.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace cullkit {

namespace {

enum class Side : std::uint8_t { front, back, on, straddle };

}  // namespace

struct BspBuilder {
  Bsp& bsp;
  const BspConfig& cfg;
  const TriangleMeshView* mesh;  // geometry BSP when set
  float eps{0.0f};
  std::size_t reference_budget{0};
  std::size_t references{0};

  // Shared by both Bsp::build overloads once bounds and ids are filled: the whole tree from
  // every primitive, planes relative to the centre of all bounds (better float precision).
  void build_root() {
    bsp.ref_count_.assign(bsp.ids_.size(), 0u);
    if (bsp.ids_.empty()) return;
    Aabb all;
    for (const Aabb& b : bsp.bounds_) all.expand(b);
    bsp.origin_ = all.center();
    if (mesh != nullptr) eps = cfg.coplanar_epsilon * glm::length(all.max - all.min);
    std::vector<std::uint32_t> refs(bsp.ids_.size());
    for (std::size_t i = 0; i < refs.size(); ++i) refs[i] = static_cast<std::uint32_t>(i);
    references = refs.size();
    reference_budget = static_cast<std::size_t>(static_cast<double>(cfg.max_reference_factor) *
                                                static_cast<double>(refs.size()));
    make_node(0);
    build(0, std::move(refs), 0);
  }

  Side side_of(std::uint32_t p, const Plane& pl) const noexcept {
    if (mesh != nullptr) {
      float lo = std::numeric_limits<float>::infinity();
      float hi = -std::numeric_limits<float>::infinity();
      for (int k = 0; k < 3; ++k) {
        const float d = pl.distance(mesh->vertex(p, k) - bsp.origin_);
        lo = std::min(lo, d);
        hi = std::max(hi, d);
      }
      if (lo >= -eps && hi <= eps) return Side::on;
      if (lo >= 0.0f) return Side::front;
      if (hi <= 0.0f) return Side::back;
      return Side::straddle;
    }
    const Aabb& b = bsp.bounds_[p];
    const float dc = pl.distance(b.center() - bsp.origin_);
    const float r = glm::dot(glm::abs(pl.normal), b.half_extents());
    if (dc - r >= 0.0f) return Side::front;
    if (dc + r <= 0.0f) return Side::back;
    return Side::straddle;
  }

  void candidate_planes(const std::vector<std::uint32_t>& refs, std::vector<Plane>& out) const {
    out.clear();
    const std::size_t n = refs.size();
    const std::size_t samples = std::min<std::size_t>(cfg.candidates, n);
    for (std::size_t s = 0; s < samples; ++s) {
      const std::uint32_t p = refs[(s * n) / samples];
      if (mesh != nullptr) {
        const glm::vec3 a = mesh->vertex(p, 0) - bsp.origin_;
        const glm::vec3 nrm = glm::cross(mesh->vertex(p, 1) - a, mesh->vertex(p, 2) - a);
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
  }

  std::uint32_t make_node(std::uint32_t depth) {
    const auto index = static_cast<std::uint32_t>(bsp.nodes_.size());
    bsp.nodes_.emplace_back();
    bsp.content_.emplace_back();
    bsp.depth_.push_back(depth);
    return index;
  }

  void store(std::uint32_t index, const std::vector<std::uint32_t>& refs) {
    if (bsp.refs_.size() + refs.size() > max_index_primitives) {
      throw SpatialBuildError("Bsp: more than " + std::to_string(max_index_primitives) + " references");
    }
    bsp.nodes_[index].first = static_cast<std::uint32_t>(bsp.refs_.size());
    bsp.nodes_[index].count = static_cast<std::uint32_t>(refs.size());
    for (std::uint32_t p : refs) {
      bsp.refs_.push_back(p);
      ++bsp.ref_count_[p];
    }
  }

  Aabb build(std::uint32_t index, std::vector<std::uint32_t> refs, std::uint32_t depth) {
    Aabb content;
    for (std::uint32_t p : refs) content.expand(bsp.bounds_[p]);
    const std::size_t n = refs.size();
    bool make_leaf = n <= cfg.max_leaf_size || depth >= cfg.max_depth || references > reference_budget;
    Plane best_plane;
    float best_cost = std::numeric_limits<float>::infinity();
    if (!make_leaf) {
      std::vector<Plane> planes;
      candidate_planes(refs, planes);
      for (const Plane& pl : planes) {
        std::size_t counts[4] = {0, 0, 0, 0};
        for (std::uint32_t p : refs) ++counts[static_cast<int>(side_of(p, pl))];
        const std::size_t front = counts[0] + counts[3];
        const std::size_t back = counts[1] + counts[3];
        if (front >= n || back >= n) continue;  // no progress
        const float cost =
            cfg.split_weight * static_cast<float>(counts[3]) +
            cfg.balance_weight * std::abs(static_cast<float>(counts[0]) - static_cast<float>(counts[1]));
        if (cost < best_cost) {
          best_cost = cost;
          best_plane = pl;
        }
      }
      make_leaf = !std::isfinite(best_cost);
    }
    if (make_leaf) {
      store(index, refs);
      bsp.content_[index] = content;
      return content;
    }
    std::vector<std::uint32_t> front, back, on;
    for (std::uint32_t p : refs) {
      switch (side_of(p, best_plane)) {
        case Side::front:
          front.push_back(p);
          break;
        case Side::back:
          back.push_back(p);
          break;
        case Side::on:
          on.push_back(p);
          break;
        case Side::straddle:
          front.push_back(p);
          back.push_back(p);
          ++references;
          break;
      }
    }
    refs.clear();
    refs.shrink_to_fit();
    store(index, on);
    bsp.nodes_[index].plane = best_plane;
    const std::uint32_t f = make_node(depth + 1);
    bsp.nodes_[index].front = f;
    build(f, std::move(front), depth + 1);
    const std::uint32_t b = make_node(depth + 1);
    bsp.nodes_[index].back = b;
    build(b, std::move(back), depth + 1);
    bsp.content_[index] = content;
    return content;
  }
};

Bsp Bsp::build(std::span<const BoxPrimitive> primitives, const BspConfig& config) {
  Bsp bsp;
  bsp.config_ = config;
  detail::boxes_from("Bsp", primitives, bsp.bounds_, bsp.ids_);
  BspBuilder{bsp, bsp.config_, nullptr}.build_root();
  return bsp;
}

Bsp Bsp::build(const TriangleMeshView& mesh, const BspConfig& config) {
  Bsp bsp;
  bsp.config_ = config;
  detail::boxes_from("Bsp", mesh, bsp.bounds_, bsp.ids_);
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
                sizeof(std::uint32_t);
  return s;
}

}  // namespace cullkit
