// RayBvh: collapse of a binary BVH into 4-wide SoA nodes and Triangle4 leaf blocks, and the
// closest-hit / any-hit traversal with 4-wide (SSE2, the x86-64 baseline) box and edge tests.
//
// Bit-identity with the scalar reference (detail::RayBoxTester, intersect_triangle_sheared):
// every lane performs the same IEEE single-precision operations in the same order (SSE2 has no
// fused multiply-add, so nothing is contracted), _mm_max_ps(a, b) / _mm_min_ps(a, b) are exactly
// the scalar selects `a > b ? a : b` / `a < b ? a : b` (including a NaN first operand, which
// yields b), _mm_cmpneq_ps is C++ `!=` (true for NaN), and the rare double-precision steps (edge
// functions at an exact zero, the plane-equation t) call the same inline functions per lane.
#include <cullkit/spatial/build_error.hpp>
#include <cullkit/spatial/detail/ray_box.hpp>
#include <cullkit/spatial/ray_bvh.hpp>
#include <cullkit/spatial/triangle_intersector.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#if defined(__SSE2__) || defined(_M_X64)
#include <emmintrin.h>
#define CULLKIT_RAY_BVH_SSE2 1
#endif

namespace cullkit {

namespace {

// ---- 4-wide float helpers: SSE2, or plain lane loops on other targets ------------------------

#if defined(CULLKIT_RAY_BVH_SSE2)
struct F4 {
  __m128 v;
};
CULLKIT_ALWAYS_INLINE F4 load4(const float* p) {
  return {_mm_load_ps(p)};
}
CULLKIT_ALWAYS_INLINE F4 splat(float x) {
  return {_mm_set1_ps(x)};
}
CULLKIT_ALWAYS_INLINE void store4(float* p, F4 a) {
  _mm_storeu_ps(p, a.v);
}
CULLKIT_ALWAYS_INLINE F4 operator+(F4 a, F4 b) {
  return {_mm_add_ps(a.v, b.v)};
}
CULLKIT_ALWAYS_INLINE F4 operator-(F4 a, F4 b) {
  return {_mm_sub_ps(a.v, b.v)};
}
CULLKIT_ALWAYS_INLINE F4 operator*(F4 a, F4 b) {
  return {_mm_mul_ps(a.v, b.v)};
}
// a > b ? a : b per lane (b when either is NaN).
CULLKIT_ALWAYS_INLINE F4 select_greater(F4 a, F4 b) {
  return {_mm_max_ps(a.v, b.v)};
}
// a < b ? a : b per lane (b when either is NaN).
CULLKIT_ALWAYS_INLINE F4 select_less(F4 a, F4 b) {
  return {_mm_min_ps(a.v, b.v)};
}
// Comparison results as 4-bit lane masks (bit i = lane i).
CULLKIT_ALWAYS_INLINE unsigned mask_le(F4 a, F4 b) {
  return static_cast<unsigned>(_mm_movemask_ps(_mm_cmple_ps(a.v, b.v)));
}
CULLKIT_ALWAYS_INLINE unsigned mask_lt(F4 a, F4 b) {
  return static_cast<unsigned>(_mm_movemask_ps(_mm_cmplt_ps(a.v, b.v)));
}
CULLKIT_ALWAYS_INLINE unsigned mask_gt(F4 a, F4 b) {
  return static_cast<unsigned>(_mm_movemask_ps(_mm_cmpgt_ps(a.v, b.v)));
}
CULLKIT_ALWAYS_INLINE unsigned mask_eq(F4 a, F4 b) {
  return static_cast<unsigned>(_mm_movemask_ps(_mm_cmpeq_ps(a.v, b.v)));
}
CULLKIT_ALWAYS_INLINE unsigned mask_ne(F4 a, F4 b) {
  return static_cast<unsigned>(_mm_movemask_ps(_mm_cmpneq_ps(a.v, b.v)));
}
#else
struct F4 {
  float v[4];
};
template <class Op>
CULLKIT_ALWAYS_INLINE F4 lanes(F4 a, F4 b, Op op) {
  F4 r;
  for (int i = 0; i < 4; ++i) r.v[i] = op(a.v[i], b.v[i]);
  return r;
}
template <class Op>
CULLKIT_ALWAYS_INLINE unsigned lane_mask(F4 a, F4 b, Op op) {
  unsigned m = 0;
  for (int i = 0; i < 4; ++i) m |= op(a.v[i], b.v[i]) ? 1u << i : 0u;
  return m;
}
CULLKIT_ALWAYS_INLINE F4 load4(const float* p) {
  return {{p[0], p[1], p[2], p[3]}};
}
CULLKIT_ALWAYS_INLINE F4 splat(float x) {
  return {{x, x, x, x}};
}
CULLKIT_ALWAYS_INLINE void store4(float* p, F4 a) {
  for (int i = 0; i < 4; ++i) p[i] = a.v[i];
}
CULLKIT_ALWAYS_INLINE F4 operator+(F4 a, F4 b) {
  return lanes(a, b, [](float x, float y) { return x + y; });
}
CULLKIT_ALWAYS_INLINE F4 operator-(F4 a, F4 b) {
  return lanes(a, b, [](float x, float y) { return x - y; });
}
CULLKIT_ALWAYS_INLINE F4 operator*(F4 a, F4 b) {
  return lanes(a, b, [](float x, float y) { return x * y; });
}
CULLKIT_ALWAYS_INLINE F4 select_greater(F4 a, F4 b) {
  return lanes(a, b, [](float x, float y) { return x > y ? x : y; });
}
CULLKIT_ALWAYS_INLINE F4 select_less(F4 a, F4 b) {
  return lanes(a, b, [](float x, float y) { return x < y ? x : y; });
}
CULLKIT_ALWAYS_INLINE unsigned mask_le(F4 a, F4 b) {
  return lane_mask(a, b, [](float x, float y) { return x <= y; });
}
CULLKIT_ALWAYS_INLINE unsigned mask_lt(F4 a, F4 b) {
  return lane_mask(a, b, [](float x, float y) { return x < y; });
}
CULLKIT_ALWAYS_INLINE unsigned mask_gt(F4 a, F4 b) {
  return lane_mask(a, b, [](float x, float y) { return x > y; });
}
CULLKIT_ALWAYS_INLINE unsigned mask_eq(F4 a, F4 b) {
  return lane_mask(a, b, [](float x, float y) { return x == y; });
}
CULLKIT_ALWAYS_INLINE unsigned mask_ne(F4 a, F4 b) {
  return lane_mask(a, b, [](float x, float y) { return x != y; });
}
#endif

CULLKIT_ALWAYS_INLINE int lowest_bit(unsigned m) {
  return __builtin_ctz(m);
}

float surface_area(const Aabb& b) {
  const glm::vec3 d = glm::max(b.max - b.min, glm::vec3(0.0f));
  return 2.0f * (d.x * d.y + d.y * d.z + d.z * d.x);
}

// ---- build --------------------------------------------------------------------------------------

struct Collapser {
  std::span<const BvhNode> in;
  std::span<const PrimitiveId> leaf_ids;
  const TriangleMeshView& mesh;
  std::uint32_t leaf_max;
  std::vector<std::uint32_t> first;  // first leaf slot of each binary subtree
  std::vector<std::uint32_t> count;  // triangles of each binary subtree
  std::vector<RayBvhNode>& nodes;
  std::vector<TriangleBlock>& blocks;
  std::vector<PrimitiveId>& ids;
  std::size_t leaves{0};
  std::uint32_t depth{0};

  [[nodiscard]] bool leaf_like(std::uint32_t b) const { return in[b].count > 0 || count[b] <= leaf_max; }

  // Gathers the triangles of binary subtree b (leaf slots in order) into whole blocks.
  std::uint32_t make_leaf(std::uint32_t b) {
    const auto block0 = static_cast<std::uint32_t>(blocks.size());
    const std::uint32_t n = count[b];
    const std::uint32_t block_count = (n + 3) / 4;
    if (static_cast<std::size_t>(block0) + block_count >= RayBvhNode::leaf_flag) {
      throw SpatialBuildError("RayBvh: more than 2^31 triangle blocks");
    }
    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    TriangleBlock empty;
    std::fill(&empty.v[0][0][0], &empty.v[0][0][0] + 36, nan);
    blocks.resize(blocks.size() + block_count, empty);
    ids.resize(blocks.size() * 4, RayHit::none);
    const std::size_t triangle_total = mesh.triangle_count();
    for (std::uint32_t j = 0; j < n; ++j) {
      const std::size_t slot = static_cast<std::size_t>(first[b]) + j;
      const PrimitiveId id = leaf_ids[slot];
      TriangleBlock& blk = blocks[block0 + j / 4];
      const std::uint32_t lane = j % 4;
      for (std::size_t k = 0; k < 3; ++k) {
        const std::uint32_t vi =
            id < triangle_total ? mesh.indices[3 * static_cast<std::size_t>(id) + k] : ~0u;
        const glm::vec3 p = vi < mesh.positions.size() ? mesh.positions[vi] : glm::vec3(nan);
        for (int a = 0; a < 3; ++a) blk.v[k][a][lane] = p[a];
      }
      ids[4 * static_cast<std::size_t>(block0) + j] = id;
    }
    ++leaves;
    return block0;
  }

  static void set_child_box(RayBvhNode& node, int i, const Aabb& box) {
    for (int a = 0; a < 3; ++a) {
      node.bounds[a][i] = box.min[a];
      node.bounds[3 + a][i] = box.max[a];
    }
  }

  // Emits the wide node for binary nodes `kids` (1 or 2 to start with), opening the inner child
  // of largest surface area until four children are collected or all are leaf-like.
  std::uint32_t emit(std::array<std::uint32_t, 4> kids, int k, std::uint32_t level) {
    while (k < 4) {
      int pick = -1;
      float best = -1.0f;
      for (int i = 0; i < k; ++i) {
        if (leaf_like(kids[i])) continue;
        const float a = surface_area(in[kids[i]].box);
        if (a > best) {
          best = a;
          pick = i;
        }
      }
      if (pick < 0) break;
      const std::uint32_t c = kids[pick];
      for (int i = k; i > pick + 1; --i) kids[i] = kids[i - 1];
      kids[pick] = c + 1;
      kids[pick + 1] = in[c].first;
      ++k;
    }
    depth = std::max(depth, level + 1);
    const auto index = static_cast<std::uint32_t>(nodes.size());
    RayBvhNode node{};
    for (int i = 0; i < 4; ++i) {
      for (int a = 0; a < 3; ++a) {
        node.bounds[a][i] = std::numeric_limits<float>::infinity();
        node.bounds[3 + a][i] = -std::numeric_limits<float>::infinity();
      }
      node.child[i] = RayBvhNode::leaf_flag;
      node.triangles[i] = 0;
    }
    nodes.push_back(node);
    for (int i = 0; i < k; ++i) {
      const std::uint32_t c = kids[i];
      std::uint32_t ref = 0;
      std::uint32_t tris = 0;
      if (leaf_like(c)) {
        ref = RayBvhNode::leaf_flag | make_leaf(c);
        tris = count[c];
      } else {
        ref = emit({c + 1, in[c].first, 0, 0}, 2, level + 1);
      }
      RayBvhNode& out = nodes[index];  // emit() may have reallocated
      set_child_box(out, i, in[c].box);
      out.child[i] = ref;
      out.triangles[i] = tris;
    }
    return index;
  }
};

}  // namespace

RayBvh RayBvh::build(std::span<const BvhNode> nodes, std::span<const PrimitiveId> leaf_ids,
                     const TriangleMeshView& mesh, const RayBvhConfig& config) {
  RayBvh out;
  if (nodes.empty()) return out;
  const std::size_t n = nodes.size();
  Collapser c{nodes,      leaf_ids,    mesh,    std::clamp(config.max_leaf_triangles, 1u, 64u), {}, {},
              out.nodes_, out.blocks_, out.ids_};
  c.first.resize(n);
  c.count.resize(n);
  // Preorder: both children of node i have larger indices, so one reverse pass sums subtrees.
  for (std::size_t i = n; i-- > 0;) {
    const BvhNode& b = nodes[i];
    if (b.count > 0) {
      if (static_cast<std::size_t>(b.first) + b.count > leaf_ids.size()) {
        throw SpatialBuildError("RayBvh: leaf " + std::to_string(i) + " is past the leaf ids");
      }
      c.first[i] = b.first;
      c.count[i] = b.count;
    } else {
      if (i + 1 >= n || b.first <= i || b.first >= n) {
        throw SpatialBuildError("RayBvh: inner node " + std::to_string(i) + " has bad child indices");
      }
      c.first[i] = c.first[i + 1];
      c.count[i] = c.count[i + 1] + c.count[b.first];
    }
  }
  out.nodes_.reserve(n / 2 + 1);
  out.blocks_.reserve(leaf_ids.size() / 2 + 1);
  if (c.leaf_like(0)) {
    // A root that is a leaf still gets a wide node (one child), so traversal starts at a node.
    c.emit({0, 0, 0, 0}, 1, 0);
  } else {
    c.emit({1, nodes[0].first, 0, 0}, 2, 0);
  }
  out.leaves_ = c.leaves;
  out.depth_ = c.depth;
  if (3 * static_cast<std::size_t>(out.depth_) + 1 > stack_capacity) {
    throw SpatialBuildError("RayBvh: tree depth " + std::to_string(out.depth_) +
                            " exceeds the traversal stack");
  }
  return out;
}

namespace {

// Per-ray constants of both 4-wide tests.
struct WideRay {
  WatertightRay shear;
  float tmin;
  // Slab test: origin and inverse direction per axis, and which bounds row is near / far.
  F4 origin[3];
  F4 inv[3];
  int near_row[3];
  int far_row[3];
  // Edge test: origin and shear along the sheared axes.
  F4 o_kx, o_ky, o_kz, sx, sy;

  explicit WideRay(const Ray& ray) : shear(WatertightRay::of(ray)), tmin(ray.tmin) {
    const detail::RayBoxTester tester(ray);  // the scalar reference's inverse and signs
    for (int a = 0; a < 3; ++a) {
      origin[a] = splat(ray.origin[a]);
      inv[a] = splat(tester.inv[a]);
      near_row[a] = tester.sign[a] ? 3 + a : a;
      far_row[a] = tester.sign[a] ? a : 3 + a;
    }
    o_kx = splat(shear.origin[shear.kx]);
    o_ky = splat(shear.origin[shear.ky]);
    o_kz = splat(shear.origin[shear.kz]);
    sx = splat(shear.sx);
    sy = splat(shear.sy);
  }

  // Slab test of the four children clamped to [tmin, tmax]: lanes hit as a bit mask, entry
  // distances into t_enter. Conservative, and lane for lane the scalar RayBoxTester::hit(): the
  // exit distance of each slab is widened by 8 float epsilons (relative) before the
  // multiplication by the inverse direction, which covers the rounding of the two subtractions
  // and products (at most a few ulp, Ize 2013), so a box the exact ray enters within
  // [tmin, tmax] is never dropped. Entry distances are not widened: they order the children and
  // a subtree whose entry exceeds the best t so far is skipped (as in the binary traversal), which
  // can only lose a triangle hit within the entry's rounding (an ulp) of the best t. A zero direction
  // component gives inv = +-inf; an origin on that slab plane gives 0 * inf = NaN, which the selects ignore
  // (the closed slab contains the ray); empty child boxes (min +inf, max -inf) give entry +inf > exit -inf
  // and never hit.
  CULLKIT_ALWAYS_INLINE unsigned boxes(const RayBvhNode& node, float tmax, float* t_enter) const {
    const F4 widen = splat(1.0f + 8.0f * std::numeric_limits<float>::epsilon());
    F4 lo = splat(tmin);
    F4 hi = splat(tmax);
    for (int a = 0; a < 3; ++a) {
      const F4 tn = (load4(node.bounds[near_row[a]]) - origin[a]) * inv[a];
      const F4 tf = ((load4(node.bounds[far_row[a]]) - origin[a]) * widen) * inv[a];
      lo = select_greater(tn, lo);
      hi = select_less(tf, hi);
    }
    store4(t_enter, lo);
    return mask_le(lo, hi);
  }

  // Lanes of `valid` (bit mask) whose triangle the ray passes through (the watertight edge
  // test of intersect_triangle_sheared, 4-wide); t is decided afterwards per lane.
  CULLKIT_ALWAYS_INLINE unsigned inside(const TriangleBlock& blk, unsigned valid) const {
    const int kx = shear.kx, ky = shear.ky, kz = shear.kz;
    const F4 az = load4(blk.v[0][kz]) - o_kz;
    const F4 bz = load4(blk.v[1][kz]) - o_kz;
    const F4 cz = load4(blk.v[2][kz]) - o_kz;
    const F4 ax = (load4(blk.v[0][kx]) - o_kx) - sx * az;
    const F4 ay = (load4(blk.v[0][ky]) - o_ky) - sy * az;
    const F4 bx = (load4(blk.v[1][kx]) - o_kx) - sx * bz;
    const F4 by = (load4(blk.v[1][ky]) - o_ky) - sy * bz;
    const F4 cx = (load4(blk.v[2][kx]) - o_kx) - sx * cz;
    const F4 cy = (load4(blk.v[2][ky]) - o_ky) - sy * cz;
    F4 u = cx * by - cy * bx;
    F4 v = ax * cy - ay * cx;
    F4 e = bx * ay - by * ax;
    const F4 zero = splat(0.0f);
    const unsigned exact_zero = (mask_eq(u, zero) | mask_eq(v, zero) | mask_eq(e, zero)) & valid;
    if (exact_zero != 0) [[unlikely]] {
      alignas(16) float l[9][4];
      const F4 rows[9] = {ax, ay, bx, by, cx, cy, u, v, e};
      for (int r = 0; r < 9; ++r) store4(l[r], rows[r]);
      for (unsigned m = exact_zero; m != 0; m &= m - 1) {
        const int i = lowest_bit(m);
        refine_edge_functions(l[0][i], l[1][i], l[2][i], l[3][i], l[4][i], l[5][i], l[6][i], l[7][i],
                              l[8][i]);
      }
      u = load4(l[6]);
      v = load4(l[7]);
      e = load4(l[8]);
    }
    const unsigned negative = mask_lt(u, zero) | mask_lt(v, zero) | mask_lt(e, zero);
    const unsigned positive = mask_gt(u, zero) | mask_gt(v, zero) | mask_gt(e, zero);
    const unsigned not_degenerate = mask_ne((u + v) + e, zero);  // true for NaN, as scalar `!=`
    return valid & ~(negative & positive) & not_degenerate;
  }
};

// Lanes of a leaf's block b that hold triangles (count = triangles left in the leaf).
CULLKIT_ALWAYS_INLINE unsigned valid_lanes(std::uint32_t remaining) {
  return remaining >= 4 ? 0xfu : (1u << remaining) - 1u;
}

struct StackItem {
  std::uint32_t ref;
  std::uint32_t triangles;
  float t;
};

// Every triangle of the leaf `leaf` whose edge test the ray passes and whose plane it meets in
// [tmin, tmax] (tmax read at each call, it shrinks as hits are found): on_hit(t, id), which
// returns true to stop the scan (any hit). Returns true when it stopped.
template <class OnHit>
CULLKIT_ALWAYS_INLINE bool scan_leaf(const WideRay& wr, const StackItem& leaf,
                                     std::span<const TriangleBlock> blocks, std::span<const PrimitiveId> ids,
                                     float tmin, const float& tmax, OnHit&& on_hit) {
  const std::uint32_t block0 = leaf.ref & ~RayBvhNode::leaf_flag;
  for (std::uint32_t j = 0; j < leaf.triangles; j += 4) {
    const TriangleBlock& blk = blocks[block0 + j / 4];
    for (unsigned m = wr.inside(blk, valid_lanes(leaf.triangles - j)); m != 0; m &= m - 1) {
      const int i = lowest_bit(m);
      const glm::vec3 a(blk.v[0][0][i], blk.v[0][1][i], blk.v[0][2][i]);
      const glm::vec3 b(blk.v[1][0][i], blk.v[1][1][i], blk.v[1][2][i]);
      const glm::vec3 c(blk.v[2][0][i], blk.v[2][1][i], blk.v[2][2][i]);
      float t = 0.0f;
      if (plane_hit_parameter(wr.shear, a, b, c, t) && t >= tmin && t <= tmax &&
          t < std::numeric_limits<float>::infinity() &&
          on_hit(t, ids[4 * static_cast<std::size_t>(block0) + j + static_cast<std::uint32_t>(i)])) {
        return true;
      }
    }
  }
  return false;
}

}  // namespace

RayHit RayBvh::closest_hit(const Ray& ray) const noexcept {
  RayHit best;
  if (nodes_.empty() || !detail::ray_is_traceable(ray)) return best;
  const WideRay wr(ray);
  if (!wr.shear.valid) return best;
  float tmax = ray.tmax;
  StackItem stack[stack_capacity];
  std::size_t sp = 0;
  StackItem cur{0u, 0u, ray.tmin};
  for (;;) {
    if (cur.ref & RayBvhNode::leaf_flag) {
      (void)scan_leaf(wr, cur, blocks_, ids_, ray.tmin, tmax, [&](float t, PrimitiveId id) {
        // An exact tie (shared edge or vertex, duplicate triangle) goes to the smaller id, so
        // the answer does not depend on the visiting order or the leaf size.
        if (t < tmax || id < best.id) {
          tmax = t;
          best.t = t;
          best.id = id;
        }
        return false;
      });
    } else {
      const RayBvhNode& node = nodes_[cur.ref];
      alignas(16) float t_enter[4];
      unsigned hits = wr.boxes(node, tmax, t_enter);
      if (hits != 0) {
        if ((hits & (hits - 1)) == 0) {  // one child: descend without touching the stack
          const int i = lowest_bit(hits);
          cur = {node.child[i], node.triangles[i], t_enter[i]};
          continue;
        }
        // Several: order by entry distance (insertion sort, stable), push the far ones.
        StackItem order[4];
        int k = 0;
        for (; hits != 0; hits &= hits - 1) {
          const int i = lowest_bit(hits);
          const StackItem item{node.child[i], node.triangles[i], t_enter[i]};
          int p = k++;
          while (p > 0 && order[p - 1].t > item.t) {
            order[p] = order[p - 1];
            --p;
          }
          order[p] = item;
        }
        for (int i = k - 1; i > 0; --i) stack[sp++] = order[i];
        cur = order[0];
        continue;
      }
    }
    // Next subtree whose entry is not beyond the best hit so far.
    do {
      if (sp == 0) return best;
      cur = stack[--sp];
    } while (cur.t > tmax);
  }
}

bool RayBvh::any_hit(const Ray& ray) const noexcept {
  if (nodes_.empty() || !detail::ray_is_traceable(ray)) return false;
  const WideRay wr(ray);
  if (!wr.shear.valid) return false;
  StackItem stack[stack_capacity];
  std::size_t sp = 0;
  StackItem cur{0u, 0u, ray.tmin};
  for (;;) {
    if (cur.ref & RayBvhNode::leaf_flag) {
      if (scan_leaf(wr, cur, blocks_, ids_, ray.tmin, ray.tmax, [](float, PrimitiveId) { return true; })) {
        return true;
      }
    } else {
      const RayBvhNode& node = nodes_[cur.ref];
      alignas(16) float t_enter[4];
      unsigned hits = wr.boxes(node, ray.tmax, t_enter);
      if (hits != 0) {
        const int first = lowest_bit(hits);
        for (unsigned m = hits & (hits - 1); m != 0; m &= m - 1) {
          const int i = lowest_bit(m);
          stack[sp++] = {node.child[i], node.triangles[i], t_enter[i]};
        }
        cur = {node.child[first], node.triangles[first], t_enter[first]};
        continue;
      }
    }
    if (sp == 0) return false;
    cur = stack[--sp];
  }
}

}  // namespace cullkit
