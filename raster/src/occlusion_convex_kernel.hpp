#pragma once
// Internal: the convex-occluder tile kernel (OcclusionBuffer::draw_convex), written once over a
// lane type V like occlusion_tile_kernel.hpp (included by each kernel translation unit inside its
// anonymous namespace after occlusion_tile_kernel.hpp). Per pixel: inv = min over the front
// planes of (p x + q y) + r; covered = inv > 0 AND every active edge (a x + b y) + c >= 0; where
// covered, max(old, max(inv, floor)) is written. Same operations in the same order in every build.

template <class V>
float occlusion_convex_tile(const OcclusionConvex& cv, std::uint32_t active_edges, int x0, int y0,
                            float* tile) {
  const V zero = V::splat(0.0f);
  V tile_min = V::splat(__builtin_inff());
  for (int half = 0; half < 8; half += V::columns) {
    const V x = V::ramp(static_cast<float>(x0 + half));
    V ax[occlusion_convex_max_edges];
    for (int i = 0; i < cv.edge_count; ++i) ax[i] = V::splat(cv.edge[i].a) * x;
    V px[occlusion_convex_max_fronts];
    for (int f = 0; f < cv.front_count; ++f) px[f] = V::splat(cv.front[f].p) * x;
    for (int row = 0; row < 8; row += V::rows) {
      const V y = V::row_ramp(static_cast<float>(y0 + row));
      V inv = px[0] + V::splat(cv.front[0].q) * y + V::splat(cv.front[0].r);
      for (int f = 1; f < cv.front_count; ++f) {
        inv = min(inv, px[f] + V::splat(cv.front[f].q) * y + V::splat(cv.front[f].r));
      }
      typename V::mask covered = gt(inv, zero);
      for (int i = 0; i < cv.edge_count; ++i) {
        if ((active_edges & (1u << i)) == 0) continue;
        covered = mask_and(covered, ge(ax[i] + V::splat(cv.edge[i].b) * y + V::splat(cv.edge[i].c), zero));
      }
      const V value = max(inv, V::splat(cv.floor));
      float* p = tile + row * 8 + half;
      const V old = V::load(p);
      const V now = select(covered, max(old, value), old);
      now.store(p);
      tile_min = min(tile_min, now);
    }
  }
  return tile_min.reduce_min();
}
