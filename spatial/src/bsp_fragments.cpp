// Split-mode geometry BSP builder (BspConfig::split_triangles): the classic painter's-order BSP.
// Per node, candidates are the source planes of evenly sampled fragments plus the three axis
// planes through the median of the sampled centroids; cost = split_weight * straddling +
// balance_weight * |front - back| (as the plain builder). A straddling fragment is cut by the
// plane (Sutherland-Hodgman, cullkit::split_convex_polygon, on the triangle; the convex piece on
// each side fan-triangulated); fragments within epsilon of the plane stay at the node. Splitting
// continues until a node holds at most one fragment, only fragments in one plane, or a convex set
// (convex_kind()): then no two fragments of a leaf can overlap along a ray in an order the
// traversal does not know, and the far side / own / near side traversal is exact.
//
// Why it terminates: the candidates of a node include the plane of one of its fragments, which
// lies "on" it, so each side is strictly smaller than the node unless cuts add pieces; with cuts
// the hard bounds are max_depth (capped at 64, the traversal stack bound) and the fragment budget
// max_reference_factor x triangles. Pass 1 splits in parallel subtrees under the global budget
// only and is abandoned as soon as its fragment count crosses it; when the whole tree fits (the
// usual case: 1.55 fragments per triangle on zdm2) it is the result. Otherwise pass 2
// (build_levels) rebuilds breadth first and spends the budget in level order, so it runs out
// deep in the tree (per-subtree shares fixed up front, as the plain builder's, left 31 % of a
// dense soup's fragments inexact at factor 4, against 9.6 % this way). A node that a limit stops
// with fragments that are neither one, coplanar nor convex becomes an inexact leaf
// (BspFragment::exact = 0).
//
// Precision: fragments are kept in coordinates relative to the centre of the input bounds (the
// frame the planes use); a vertex within epsilon of a plane counts as on it (never cut there),
// cut points are interpolated along edges whose ends lie more than epsilon on opposite sides
// (denominator > 2 epsilon), and pieces whose doubled area is within float rounding of zero (or
// not finite) are dropped, so no sliver or NaN fragment is produced.
//
// Parallel and deterministic exactly as the plain builder: chunks per TBB task, concatenated in
// preorder by one sequential pass.
#include <cullkit/scene/clip_polygon.hpp>
#include <cullkit/spatial/build_error.hpp>

#include "bsp_build_common.hpp"
#include "bsp_fragment_builder.hpp"
#include "build_input.hpp"

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <span>
#include <string>

namespace cullkit {

namespace {

constexpr std::size_t parallel_split_threshold = 1u << 11;
constexpr std::size_t parallel_candidate_threshold = 1u << 13;
constexpr std::uint32_t split_depth_cap = Bsp::depth_limit;  // bounds the traversal stacks
constexpr std::size_t convex_leaf_limit = 512;               // convexity test is O(n^2)

enum class Side : std::uint8_t { front, back, on, straddle };

// A fragment while building: corners relative to Bsp::origin().
// corner[k] < 3: corner k is vertex corner[k] of the source (output bit-exact from the mesh);
// cut = an interpolated point (output as v + origin).
constexpr std::uint8_t cut_point = 3;
struct Piece {
  std::array<glm::vec3, 3> v;
  std::uint32_t source;
  std::array<std::uint8_t, 3> corner;
};

struct Parts {
  std::vector<BspNode> nodes;
  std::vector<Aabb> content;
  std::vector<std::uint32_t> depth;
  std::vector<Piece> pieces;
  std::vector<std::uint8_t> exact;  // per piece
  std::vector<std::uint8_t> kind;   // per node: Bsp::LeafOrder
};

struct Chunk {
  Parts parts;
  std::unique_ptr<Chunk> front;
  std::unique_ptr<Chunk> back;
};

struct Partition {
  std::vector<Piece> front, back, own;
};

}  // namespace

struct BspFragmentBuilder::Work {
  Work(Bsp& b, const BspConfig& c) : bsp(b), cfg(c) {}
  Bsp& bsp;
  const BspConfig& cfg;
  const TriangleMeshView* mesh{nullptr};
  std::vector<Plane> planes;  // source triangle planes (relative to the origin)
  float eps{0.0f};
  float min_double_area{0.0f};
  std::uint32_t max_depth{0};
  std::size_t global_budget{0};                  // max_reference_factor x triangles
  mutable std::atomic<std::size_t> produced{0};  // first pass: fragments so far
  mutable std::atomic<bool> abandoned{false};    // first pass exceeded the global budget

  Side classify(const Piece& f, const Plane& pl, std::array<float, 3>& d) const noexcept {
    bool pos = false, neg = false;
    for (int k = 0; k < 3; ++k) {
      d[static_cast<std::size_t>(k)] = pl.distance(f.v[static_cast<std::size_t>(k)]);
      pos |= d[static_cast<std::size_t>(k)] > eps;
      neg |= d[static_cast<std::size_t>(k)] < -eps;
    }
    if (pos && neg) return Side::straddle;
    if (pos) return Side::front;
    if (neg) return Side::back;
    return Side::on;
  }

  // World position of a corner: the mesh vertex itself when it is one, else origin + v.
  glm::vec3 world(const glm::vec3& v, std::uint32_t source, std::uint8_t corner) const noexcept {
    return corner < cut_point ? mesh->vertex(source, corner) : v + bsp.origin_;
  }

  // A fragment is kept when twice its area, measured along the source normal, exceeds the float
  // spacing of the relative frame squared, and stays positive after rounding to world
  // coordinates (far from the origin a thin piece can collapse or flip there; a threshold there
  // would drop whole triangles of a fine mesh far away): no zero-area, flipped or NaN fragment.
  bool usable(const std::array<glm::vec3, 3>& v, std::uint32_t source,
              const std::array<std::uint8_t, 3>& corner) const noexcept {
    const glm::vec3& nrm = planes[source].normal;
    const float local = glm::dot(glm::cross(v[1] - v[0], v[2] - v[0]), nrm);
    if (!(local > min_double_area)) return false;  // also false for NaN
    const glm::vec3 a = world(v[0], source, corner[0]);
    const glm::vec3 b = world(v[1], source, corner[1]);
    const glm::vec3 c = world(v[2], source, corner[2]);
    const float rounded = glm::dot(glm::cross(b - a, c - a), nrm);
    return rounded > 0.0f && is_finite(a) && is_finite(b) && is_finite(c);
  }

  // Fan triangulation of a convex polygon (the part of a triangle on one side of a plane).
  void emit(const std::array<glm::vec3, 4>& poly, const std::array<std::uint8_t, 4>& tags, int n,
            std::uint32_t source, std::vector<Piece>& out) const {
    for (std::size_t i = 1; i + 1 < static_cast<std::size_t>(n); ++i) {
      const Piece p{{poly[0], poly[i], poly[i + 1]}, source, {tags[0], tags[i], tags[i + 1]}};
      if (usable(p.v, source, p.corner)) out.push_back(p);
    }
  }

  // Splits the piece by the plane with signed distances d (cullkit::split_convex_polygon, Slab
  // rule): vertices within eps are on the plane and go to both sides, so cuts happen only on
  // edges crossing from > eps to < -eps. Crossing points are interpolated along the triangle's
  // edges (CutAlongEdge), as the trees have always been built (byte-identical fragments).
  void cut(const Piece& f, const std::array<float, 3>& d, std::vector<Piece>& front,
           std::vector<Piece>& back) const {
    struct Corner {
      glm::vec3 p;
      float d;
      std::uint8_t tag;
    };
    const std::array<Corner, 3> in{Corner{f.v[0], d[0], f.corner[0]}, Corner{f.v[1], d[1], f.corner[1]},
                                   Corner{f.v[2], d[2], f.corner[2]}};
    std::array<Corner, 4> fc{}, bc{};  // a triangle split by a plane: at most 4 corners a side
    std::size_t nf = 0, nb = 0;
    const bool fits = split_convex_polygon(
        std::span<const Corner>(in), std::span<Corner>(fc), std::span<Corner>(bc), nf, nb,
        [](const Corner& c) { return c.d; }, Slab{eps},
        [](const Corner& a, const Corner& b, float da, float db) {
          return Corner{CutAlongEdge{}(a.p, b.p, da, db), 0.0f, cut_point};
        });
    if (!fits) return;  // unreachable: at most two of the three edges are cut
    std::array<glm::vec3, 4> fp{}, bp{};
    std::array<std::uint8_t, 4> ft{}, bt{};
    for (std::size_t i = 0; i < nf; ++i) fp[i] = fc[i].p, ft[i] = fc[i].tag;
    for (std::size_t i = 0; i < nb; ++i) bp[i] = bc[i].p, bt[i] = bc[i].tag;
    emit(fp, ft, static_cast<int>(nf), f.source, front);
    emit(bp, bt, static_cast<int>(nb), f.source, back);
  }

  bool coplanar(const std::vector<Piece>& ps) const noexcept {
    const Plane& pl = planes[ps.front().source];
    for (const Piece& p : ps) {
      for (const glm::vec3& v : p.v) {
        if (std::abs(pl.distance(v)) > eps) return false;
      }
    }
    return true;
  }

  void candidate_planes(const std::vector<Piece>& ps, std::vector<Plane>& out) const {
    out.clear();
    const std::size_t n = ps.size();
    const std::size_t samples = std::min<std::size_t>(cfg.candidates == 0 ? 1 : cfg.candidates, n);
    std::vector<glm::vec3> centres;
    centres.reserve(samples);
    for (std::size_t s = 0; s < samples; ++s) {
      const Piece& p = ps[(s * n) / samples];
      centres.push_back((p.v[0] + p.v[1] + p.v[2]) / 3.0f);
      out.push_back(planes[p.source]);
    }
    detail::append_median_axis_planes(centres, out);
  }

  // Cheapest candidate (first in candidate order among equal costs); false when none progresses.
  // no_cut: only planes that straddle nothing (pass 2 once the budget is spent).
  bool choose(const std::vector<Piece>& ps, Plane& best_plane, std::array<std::size_t, 4>& best_counts,
              bool no_cut) const {
    std::vector<Plane> cands;
    candidate_planes(ps, cands);
    return detail::choose_cheapest_plane(
        cands, ps.size(), cfg, parallel_candidate_threshold,
        [&](std::size_t c, std::array<std::size_t, 4>& counts) {
          std::array<float, 3> d{};
          for (const Piece& p : ps) ++counts[static_cast<std::size_t>(classify(p, cands[c], d))];
          return !(no_cut && counts[3] > 0);
        },
        best_plane, best_counts);
  }

  Partition partition(const std::vector<Piece>& ps, const Plane& pl,
                      const std::array<std::size_t, 4>& counts) const {
    Partition out;
    out.front.reserve(counts[0] + 2 * counts[3]);
    out.back.reserve(counts[1] + 2 * counts[3]);
    out.own.reserve(counts[2]);
    std::array<float, 3> d{};
    for (const Piece& p : ps) {
      switch (classify(p, pl, d)) {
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
          cut(p, d, out.front, out.back);
          break;
      }
    }
    return out;
  }

  // Appends an empty node at `depth` in storage order to the parallel node arrays; its content is
  // the source triangles' boxes of `ps`, so box queries equal brute force over the input
  // triangles exactly as in the plain geometry BSP. Returns its index.
  std::uint32_t append_node(std::vector<BspNode>& nodes, std::vector<Aabb>& contents,
                            std::vector<std::uint32_t>& depths, std::vector<std::uint8_t>& kinds,
                            const std::vector<Piece>& ps, std::uint32_t depth) const {
    const auto index = static_cast<std::uint32_t>(nodes.size());
    nodes.emplace_back();
    Aabb content;
    for (const Piece& p : ps) content.expand(bsp.bounds_[p.source]);
    contents.push_back(content);
    depths.push_back(depth);
    kinds.push_back(Bsp::leaf_storage_order);
    return index;
  }

  std::uint32_t open_node(Parts& out, const std::vector<Piece>& ps, std::uint32_t depth) const {
    return append_node(out.nodes, out.content, out.depth, out.kind, ps, depth);
  }

  // Stores a node's fragments; `kind` = the order inside it (Bsp::leaf_*), `exact` = whether
  // that order is exact.
  static void store(Parts& out, std::uint32_t index, const std::vector<Piece>& ps, bool exact,
                    std::uint8_t kind) {
    out.nodes[index].first = static_cast<std::uint32_t>(out.pieces.size());
    out.nodes[index].count = static_cast<std::uint32_t>(ps.size());
    out.pieces.insert(out.pieces.end(), ps.begin(), ps.end());
    out.exact.insert(out.exact.end(), ps.size(), exact ? 1u : 0u);
    out.kind[index] = kind;
  }

  // Convex leaf: every fragment lies on or behind (outward: the fragments bound a convex region
  // and face away from it, a closed convex mesh) or on or in front of (inward: the inside of a
  // room) every other fragment's plane. A ray from any eye then crosses such a surface at most
  // twice, meeting first a fragment facing the eye (outward) or facing away (inward), so the
  // order "one facing class, then the other" (decided per fragment at query time) is exact.
  // O(n^2), only for n <= convex_leaf_limit, early exit on the first violation.
  std::uint8_t convex_kind(const std::vector<Piece>& ps) const noexcept {
    if (ps.size() > convex_leaf_limit) return Bsp::leaf_storage_order;
    int orientation = 0;  // +1: others in front (inward), -1: others behind (outward)
    for (const Piece& a : ps) {
      const Plane& pl = planes[a.source];
      for (const Piece& b : ps) {
        for (const glm::vec3& v : b.v) {
          const float d = pl.distance(v);
          const int side = d > eps ? 1 : (d < -eps ? -1 : 0);
          if (side == 0) continue;
          if (orientation == 0) orientation = side;
          if (side != orientation) return Bsp::leaf_storage_order;
        }
      }
    }
    return orientation > 0 ? Bsp::leaf_convex_inward : Bsp::leaf_convex_outward;
  }

  struct Decision {
    bool split{false};
    bool exact{true};
    std::uint8_t kind{Bsp::leaf_storage_order};
    Plane plane;
    Partition part;
  };

  // The leaf tests and the plane choice, without any budget: a leaf when the fragments are one,
  // coplanar or convex (exact), or when the depth limit or a lack of progress stops (inexact).
  Decision decide(const std::vector<Piece>& ps, std::uint32_t depth, bool no_cut = false) const {
    Decision d;
    if (ps.size() <= 1 || coplanar(ps)) return d;
    d.kind = convex_kind(ps);
    if (d.kind != Bsp::leaf_storage_order) return d;
    d.exact = false;
    if (depth >= max_depth) return d;
    std::array<std::size_t, 4> counts{};
    if (!choose(ps, d.plane, counts, no_cut)) return d;
    d.part = partition(ps, d.plane, counts);
    d.split = true;
    return d;
  }

  // Growth of the fragment count by a split (dropped slivers can shrink a node: counts as 0).
  static std::size_t growth(const std::vector<Piece>& ps, const Partition& part) noexcept {
    const std::size_t after = part.own.size() + part.front.size() + part.back.size();
    return after > ps.size() ? after - ps.size() : 0;
  }

  // Pass 1: splits under the global budget only. The growths of the unlimited tree are fixed, so
  // whether their running sum crosses the budget, and so whether the pass is abandoned, does
  // not depend on the schedule.
  Decision try_split(const std::vector<Piece>& ps, std::uint32_t depth) const {
    if (abandoned.load(std::memory_order_relaxed)) {
      Decision d;
      d.exact = false;  // the pass is discarded anyway
      return d;
    }
    Decision d = decide(ps, depth);
    if (!d.split) return d;
    const std::size_t added = growth(ps, d.part);
    if (added > 0 && produced.fetch_add(added, std::memory_order_relaxed) + added > global_budget) {
      abandoned.store(true, std::memory_order_relaxed);
      d.split = false;
    }
    return d;
  }

  void build_flat(Parts& out, std::vector<Piece> ps, std::uint32_t depth) const {
    const std::uint32_t index = open_node(out, ps, depth);
    Decision d = try_split(ps, depth);
    if (!d.split) return store(out, index, ps, d.exact, d.kind);
    ps.clear();
    ps.shrink_to_fit();
    store(out, index, d.part.own, true, Bsp::leaf_storage_order);
    out.nodes[index].plane = d.plane;
    out.nodes[index].front = index + 1;
    build_flat(out, std::move(d.part.front), depth + 1);
    out.nodes[index].back = static_cast<std::uint32_t>(out.nodes.size());
    build_flat(out, std::move(d.part.back), depth + 1);
  }

  std::unique_ptr<Chunk> build_chunk(std::vector<Piece> ps, std::uint32_t depth) const {
    auto chunk = std::make_unique<Chunk>();
    if (ps.size() < parallel_split_threshold) {
      build_flat(chunk->parts, std::move(ps), depth);
      return chunk;
    }
    Parts& out = chunk->parts;
    const std::uint32_t index = open_node(out, ps, depth);
    Decision d = try_split(ps, depth);
    if (!d.split) {
      store(out, index, ps, d.exact, d.kind);
      return chunk;
    }
    ps.clear();
    ps.shrink_to_fit();
    store(out, index, d.part.own, true, Bsp::leaf_storage_order);
    out.nodes[index].plane = d.plane;
    tbb::parallel_invoke([&] { chunk->front = build_chunk(std::move(d.part.front), depth + 1); },
                         [&] { chunk->back = build_chunk(std::move(d.part.back), depth + 1); });
    return chunk;
  }

  // Concatenates a chunk in preorder (BspChunkStitch), with its fragments and leaf orders.
  void append(Chunk& chunk) {
    BspChunkStitch::append(
        bsp, chunk, "fragments", [](const Parts& p) { return p.pieces.size(); },
        [&](const Parts& p) {
          bsp.leaf_order_.insert(bsp.leaf_order_.end(), p.kind.begin(), p.kind.end());
          for (std::size_t i = 0; i < p.pieces.size(); ++i) {
            const Piece& piece = p.pieces[i];
            BspFragment f;
            for (std::size_t k = 0; k < 3; ++k)
              f.corners[k] = world(piece.v[k], piece.source, piece.corner[k]);
            f.source = piece.source;
            f.exact = p.exact[i];
            bsp.fragments_.push_back(f);
            bsp.refs_.push_back(piece.source);
          }
        });
  }

  // Pass 2, when the tree does not fit the budget: level by level (breadth first). The nodes of
  // a level decide in parallel (each decision depends only on its own fragments), then the
  // splits are accepted in level order while their growth fits the global budget; a node refused
  // takes the best plane that cuts nothing, if any, else becomes an inexact leaf. So the budget
  // runs out at the deepest levels, whose leaves are small, separating planes are always used,
  // and the result does not depend on the schedule.
  void build_levels(std::vector<Piece> all) {
    struct Pending {
      std::vector<Piece> ps;
      std::uint32_t node;
      std::uint32_t depth;
    };
    std::size_t total = all.size();
    std::vector<Pending> level;
    level.push_back({std::move(all), 0u, 0u});
    add_node(level.back().ps, 0);
    std::vector<Decision> decisions;
    std::vector<std::size_t> refused;
    while (!level.empty()) {
      decisions.assign(level.size(), Decision{});
      tbb::parallel_for(std::size_t{0}, level.size(),
                        [&](std::size_t i) { decisions[i] = decide(level[i].ps, level[i].depth); });
      refused.clear();
      for (std::size_t i = 0; i < level.size(); ++i) {
        if (!decisions[i].split) continue;
        const std::size_t added = growth(level[i].ps, decisions[i].part);
        if (total + added <= global_budget) {
          total += added;
        } else {
          refused.push_back(i);
        }
      }
      // A plane that cuts nothing adds no fragment (nothing is cut, so nothing is dropped).
      tbb::parallel_for(std::size_t{0}, refused.size(), [&](std::size_t k) {
        const std::size_t i = refused[k];
        decisions[i] = decide(level[i].ps, level[i].depth, true);
      });
      std::vector<Pending> next;
      for (std::size_t i = 0; i < level.size(); ++i) {
        Pending& p = level[i];
        Decision& d = decisions[i];
        if (!d.split) {
          add_fragments(p.node, p.ps, d.exact, d.kind);
        } else {
          add_fragments(p.node, d.part.own, true, Bsp::leaf_storage_order);
          bsp.nodes_[p.node].plane = d.plane;
          const std::uint32_t front = add_node(d.part.front, p.depth + 1);
          const std::uint32_t back = add_node(d.part.back, p.depth + 1);
          bsp.nodes_[p.node].front = front;
          bsp.nodes_[p.node].back = back;
          next.push_back({std::move(d.part.front), front, p.depth + 1});
          next.push_back({std::move(d.part.back), back, p.depth + 1});
        }
        p.ps = {};
        d = Decision{};
      }
      level = std::move(next);
    }
  }

  std::uint32_t add_node(const std::vector<Piece>& ps, std::uint32_t depth) {
    if (bsp.nodes_.size() + 1 >= BspNode::none) throw SpatialBuildError("Bsp: more than 2^32 - 2 nodes");
    return append_node(bsp.nodes_, bsp.content_, bsp.depth_, bsp.leaf_order_, ps, depth);
  }

  void add_fragments(std::uint32_t node, const std::vector<Piece>& ps, bool exact, std::uint8_t kind) {
    if (bsp.fragments_.size() + ps.size() > max_index_primitives) {
      throw SpatialBuildError("Bsp: more than " + std::to_string(max_index_primitives) + " fragments");
    }
    bsp.nodes_[node].first = static_cast<std::uint32_t>(bsp.fragments_.size());
    bsp.nodes_[node].count = static_cast<std::uint32_t>(ps.size());
    bsp.leaf_order_[node] = kind;
    for (const Piece& piece : ps) {
      BspFragment f;
      for (std::size_t k = 0; k < 3; ++k) f.corners[k] = world(piece.v[k], piece.source, piece.corner[k]);
      f.source = piece.source;
      f.exact = exact ? 1u : 0u;
      bsp.fragments_.push_back(f);
      bsp.refs_.push_back(piece.source);
    }
  }
};

void BspFragmentBuilder::build(Bsp& bsp, const TriangleMeshView& mesh) {
  // A NaN epsilon would classify every fragment as on every plane: one leaf claimed exact.
  if (!(bsp.config_.coplanar_epsilon >= 0.0f) || !std::isfinite(bsp.config_.coplanar_epsilon)) {
    throw SpatialBuildError("Bsp: coplanar_epsilon " + std::to_string(bsp.config_.coplanar_epsilon) +
                            " must be finite and >= 0 with split_triangles");
  }
  bsp.split_ = true;
  const std::size_t n = bsp.ids_.size();
  bsp.ref_count_.assign(n, 0u);
  bsp.straddled_.assign(n, 0u);
  if (n == 0) return;
  Work work{bsp, bsp.config_};
  work.mesh = &mesh;
  Aabb all;
  for (const Aabb& b : bsp.bounds_) all.expand(b);
  bsp.origin_ = all.center();
  const float diagonal = glm::length(all.max - all.min);
  // The plane epsilon never drops below rounding of the relative coordinates, so a fragment
  // always lies "on" its own plane (the termination argument needs that).
  const float rounding = 16.0f * std::numeric_limits<float>::epsilon() * diagonal;
  work.eps = std::max(bsp.config_.coplanar_epsilon * diagonal, rounding);
  const float spacing = 4.0f * std::numeric_limits<float>::epsilon() * diagonal;
  work.min_double_area = spacing * spacing;
  work.max_depth = std::min(bsp.config_.max_depth, split_depth_cap);
  const float coordinate = std::max(glm::length(all.min), glm::length(all.max));
  bsp.plane_slack_ =
      std::max(work.eps, 8.0f * std::numeric_limits<float>::epsilon() * (coordinate + diagonal));

  work.planes.resize(n);
  std::vector<Piece> pieces;
  pieces.reserve(n);
  for (std::size_t t = 0; t < n; ++t) {
    const glm::vec3 a = mesh.vertex(t, 0) - bsp.origin_;
    const glm::vec3 b = mesh.vertex(t, 1) - bsp.origin_;
    const glm::vec3 c = mesh.vertex(t, 2) - bsp.origin_;
    const glm::vec3 nrm = glm::cross(b - a, c - a);
    const float len = glm::length(nrm);
    if (!(len > 0.0f) || !std::isfinite(len)) continue;  // zero-area triangle: skipped (documented)
    const glm::vec3 u = nrm / len;
    work.planes[t] = Plane{u, -glm::dot(u, (a + b + c) / 3.0f)};
    const Piece whole{{a, b, c}, static_cast<std::uint32_t>(t), {0, 1, 2}};
    if (work.usable(whole.v, whole.source, whole.corner)) pieces.push_back(whole);
  }
  const double budget = std::max(1.0, static_cast<double>(bsp.config_.max_reference_factor)) *
                        static_cast<double>(pieces.size());
  work.global_budget = static_cast<std::size_t>(std::min(budget, 4.0e9));
  work.produced = pieces.size();
  // Pass 1: split freely until every leaf is exact (or the depth limit), in parallel subtrees;
  // kept when the whole tree fits the global budget. Pass 2 only when it does not.
  std::unique_ptr<Chunk> root = work.build_chunk(pieces, 0);
  if (work.abandoned.load()) {
    root.reset();
    work.build_levels(std::move(pieces));
  } else {
    work.append(*root);
  }
  bsp.source_planes_ = std::move(work.planes);
  for (std::uint32_t p : bsp.refs_) ++bsp.ref_count_[p];
  for (std::size_t p = 0; p < n; ++p) bsp.straddled_[p] = bsp.ref_count_[p] > 1 ? 1u : 0u;
  bsp.inexact_fragments_ = 0;
  for (const BspFragment& f : bsp.fragments_) bsp.inexact_fragments_ += f.exact == 0 ? 1u : 0u;
}

}  // namespace cullkit
