// Scalar reference of the occlusion tile kernel: one lane, the same operations in the same order
// as the SIMD kernels (see occlusion_setup.hpp), so all give identical bits.
#include "occlusion_setup.hpp"

namespace cullkit::detail {
namespace {

struct V {
  static constexpr int lanes = 1, columns = 1, rows = 1;
  using mask = bool;
  float v;
  static V splat(float f) noexcept { return {f}; }
  static V row_ramp(float y0) noexcept { return splat(y0); }
  static V ramp(float x0) noexcept { return {x0}; }
  static V load(const float* p) noexcept { return {*p}; }
  static mask mask_all() noexcept { return true; }
  void store(float* p) const noexcept { *p = v; }
  [[nodiscard]] float reduce_min() const noexcept { return v; }
};
inline V operator+(V a, V b) noexcept {
  return {a.v + b.v};
}
inline V operator*(V a, V b) noexcept {
  return {a.v * b.v};
}
inline bool ge(V a, V b) noexcept {
  return a.v >= b.v;
}
inline bool gt(V a, V b) noexcept {
  return a.v > b.v;
}
inline bool mask_and(bool a, bool b) noexcept {
  return a && b;
}
inline bool mask_or(bool a, bool b) noexcept {
  return a || b;
}
inline V select(bool m, V a, V b) noexcept {
  return m ? a : b;
}
// The SSE/AVX min/max semantics: the second operand unless the first compares smaller/larger.
inline V min(V a, V b) noexcept {
  return a.v < b.v ? a : b;
}
inline V max(V a, V b) noexcept {
  return a.v > b.v ? a : b;
}

#include "occlusion_convex_kernel.hpp"
#include "occlusion_tile_kernel.hpp"

}  // namespace

float occlusion_tile_scalar(const OcclusionTriangle& tri, std::uint32_t active_edges, int x0, int y0,
                            float* tile) {
  return occlusion_tile<V>(tri, active_edges, x0, y0, tile);
}

float occlusion_convex_tile_scalar(const OcclusionConvex& cv, std::uint32_t active_edges, int x0, int y0,
                                   float* tile) {
  return occlusion_convex_tile<V>(cv, active_edges, x0, y0, tile);
}

}  // namespace cullkit::detail
