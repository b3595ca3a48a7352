#pragma once
// 4-wide triangle kernels shared by the ray layouts (RayBvh, RayKdTree): float helpers (SSE2,
// the x86-64 baseline, or plain lane loops elsewhere), the watertight edge test over a
// TriangleBlock, the leaf scan that decides t per lane, and the gathering of mesh triangles into
// blocks. Private to spatial/src.
//
// Bit-identity with the scalar reference (intersect_triangle_sheared): every lane performs the
// same IEEE single-precision operations in the same order (SSE2 has no fused multiply-add, so
// nothing is contracted), _mm_max_ps(a, b) / _mm_min_ps(a, b) are exactly the scalar selects
// `a > b ? a : b` / `a < b ? a : b` (including a NaN first operand, which yields b),
// _mm_cmpneq_ps is C++ `!=` (true for NaN), and the rare double-precision steps (edge functions
// at an exact zero, the plane-equation t) call the same inline functions per lane.
#include <cullkit/scene/triangle.hpp>
#include <cullkit/spatial/query.hpp>
#include <cullkit/spatial/triangle_block.hpp>
#include <cullkit/spatial/triangle_intersector.hpp>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#if defined(__SSE2__) || defined(_M_X64)
#include <emmintrin.h>
#define CULLKIT_TRIANGLE_BLOCK_SSE2 1
#endif

namespace cullkit::detail {

#if defined(CULLKIT_TRIANGLE_BLOCK_SSE2)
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

// Lanes of a leaf's block that hold triangles (remaining = triangles left in the leaf).
CULLKIT_ALWAYS_INLINE unsigned valid_lanes(std::uint32_t remaining) {
  return remaining >= 4 ? 0xfu : (1u << remaining) - 1u;
}

// Per-ray constants of the 4-wide watertight edge test.
struct WideTriangleTest {
  WatertightRay shear;
  F4 o_kx, o_ky, o_kz, sx, sy;  // origin and shear along the sheared axes

  explicit WideTriangleTest(const Ray& ray) : shear(WatertightRay::of(ray)) {
    o_kx = splat(shear.origin[shear.kx]);
    o_ky = splat(shear.origin[shear.ky]);
    o_kz = splat(shear.origin[shear.kz]);
    sx = splat(shear.sx);
    sy = splat(shear.sy);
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

// Every triangle of the `triangles` triangles stored from block `block0` whose edge test the ray
// passes and whose plane it meets in [tmin, tmax] (tmax read at each call, it shrinks as hits are
// found): on_hit(t, id), which returns true to stop the scan (any hit). Returns true when it
// stopped.
template <class OnHit>
CULLKIT_ALWAYS_INLINE bool scan_blocks(const WideTriangleTest& wt, std::uint32_t block0,
                                       std::uint32_t triangles, std::span<const TriangleBlock> blocks,
                                       float tmin, const float& tmax, OnHit&& on_hit) {
  for (std::uint32_t j = 0; j < triangles; j += 4) {
    const TriangleBlock& blk = blocks[block0 + j / 4];
    for (unsigned m = wt.inside(blk, valid_lanes(triangles - j)); m != 0; m &= m - 1) {
      const int i = lowest_bit(m);
      const glm::vec3 a(blk.v[0][0][i], blk.v[0][1][i], blk.v[0][2][i]);
      const glm::vec3 b(blk.v[1][0][i], blk.v[1][1][i], blk.v[1][2][i]);
      const glm::vec3 c(blk.v[2][0][i], blk.v[2][1][i], blk.v[2][2][i]);
      float t = 0.0f;
      if (plane_hit_parameter(wt.shear, a, b, c, t) && t >= tmin && t <= tmax &&
          t < std::numeric_limits<float>::infinity() && on_hit(t, blk.id[i])) {
        return true;
      }
    }
  }
  return false;
}

// Appends the triangles `triangle_ids` (indices into `mesh`) as whole blocks to `blocks`
// (RayHit::none and NaN vertices in padding lanes); returns the first block. A triangle index past
// the mesh or a vertex index past positions gives NaN vertices (never hit).
template <class BlockVector>
std::uint32_t append_triangle_blocks(std::span<const PrimitiveId> triangle_ids, const TriangleMeshView& mesh,
                                     BlockVector& blocks) {
  const auto block0 = static_cast<std::uint32_t>(blocks.size());
  constexpr float nan = std::numeric_limits<float>::quiet_NaN();
  TriangleBlock empty;
  std::fill(&empty.v[0][0][0], &empty.v[0][0][0] + 36, nan);
  std::fill(empty.id, empty.id + 4, RayHit::none);
  blocks.resize(blocks.size() + (triangle_ids.size() + 3) / 4, empty);
  const std::size_t triangle_total = mesh.triangle_count();
  for (std::size_t j = 0; j < triangle_ids.size(); ++j) {
    const PrimitiveId id = triangle_ids[j];
    TriangleBlock& blk = blocks[block0 + j / 4];
    const std::size_t lane = j % 4;
    for (std::size_t k = 0; k < 3; ++k) {
      const std::uint32_t vi = id < triangle_total ? mesh.indices[3 * static_cast<std::size_t>(id) + k] : ~0u;
      const glm::vec3 p = vi < mesh.positions.size() ? mesh.positions[vi] : glm::vec3(nan);
      for (int a = 0; a < 3; ++a) blk.v[k][a][lane] = p[a];
    }
    blk.id[lane] = id;
  }
  return block0;
}

}  // namespace cullkit::detail
