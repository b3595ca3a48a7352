#pragma once
// Internal: the occlusion tile kernel, written once over a lane type V (scalar, SSE4.1, AVX2 or
// AVX-512; see occlusion_setup.hpp for the arithmetic contract). Each translation unit includes
// this inside its own anonymous namespace after defining V and its operations, so the
// instantiations never merge across instruction sets. A vector spans V::columns pixels of a row
// (1, 4 or 8) and V::rows rows (1, or 2 for the 16-lane AVX-512 vector); V::ramp gives the lanes'
// column coordinates, V::row_ramp their row coordinates.
//
// Per pixel: covered = AND over active edges i of (E_i >= 0 OR (neighbour_i AND F1_i >= 0 AND
// F2_i >= 0)); the inverse-depth bound is A's plane, lowered to neighbour i's plane wherever
// the pixel relied on it; written (max) where covered and the bound is positive.

template <class V>
float occlusion_tile(const OcclusionTriangle& tri, std::uint32_t active_edges, int x0, int y0, float* tile) {
  static_assert(V::lanes == V::columns * V::rows && 8 % V::columns == 0 && 8 % V::rows == 0);
  const V zero = V::splat(0.0f);
  V row_min = V::splat(__builtin_inff());
  for (int half = 0; half < 8; half += V::columns) {
    const V x = V::ramp(static_cast<float>(x0 + half));
    // Per-lane x products are the same for every row.
    V ax[occlusion_max_edges];
    for (int i = 0; i < tri.edge_count; ++i) ax[i] = V::splat(tri.edge[i].a) * x;
    const V px = V::splat(tri.plane.p) * x;
    for (int row = 0; row < 8; row += V::rows) {
      const V y = V::row_ramp(static_cast<float>(y0 + row));
      V inv = max(px + V::splat(tri.plane.q) * y + V::splat(tri.plane.r), V::splat(tri.plane.floor));
      typename V::mask covered = V::mask_all();
      for (int i = 0; i < tri.edge_count; ++i) {
        if ((active_edges & (1u << i)) == 0) continue;
        const OcclusionEdge& e = tri.edge[i];
        const typename V::mask inside = ge(ax[i] + V::splat(e.b) * y + V::splat(e.c), zero);
        const int k = tri.neighbour_of_edge[i];
        if (k < 0) {
          covered = mask_and(covered, inside);
          continue;
        }
        const OcclusionNeighbour& n = tri.neighbour[k];
        const typename V::mask in_neighbour =
            mask_and(ge(V::splat(n.f1.a) * x + V::splat(n.f1.b) * y + V::splat(n.f1.c), zero),
                     ge(V::splat(n.f2.a) * x + V::splat(n.f2.b) * y + V::splat(n.f2.c), zero));
        covered = mask_and(covered, mask_or(inside, in_neighbour));
        const V inv_n = max(V::splat(n.plane.p) * x + V::splat(n.plane.q) * y + V::splat(n.plane.r),
                            V::splat(n.plane.floor));
        inv = select(inside, inv, min(inv, inv_n));
      }
      const typename V::mask write = mask_and(covered, gt(inv, zero));
      float* p = tile + row * 8 + half;
      const V old = V::load(p);
      const V now = select(write, max(old, inv), old);
      now.store(p);
      row_min = min(row_min, now);
    }
  }
  return row_min.reduce_min();
}
