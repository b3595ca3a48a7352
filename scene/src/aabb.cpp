// Axis-aligned boxes: exact construction, merging, Arvo transformation and distance queries.
#include <cullkit/scene/aabb.hpp>
#include <cullkit/scene/aabb_transform_finite.hpp>

#include <cmath>
#include <limits>

#if defined(__SSE2__) || defined(_M_X64)
#include <emmintrin.h>
#endif

namespace cullkit {

namespace {

// A box whose every component is NaN: empty() is true and no containment or overlap test passes,
// so a NaN input can never masquerade as a finite, plausible box.
Aabb nan_box() noexcept {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  return Aabb{glm::vec3(nan), glm::vec3(nan)};
}

}  // namespace

float Aabb::surface_area() const noexcept {
  if (empty()) return 0.0f;
  const glm::vec3 s = size();
  return 2.0f * (s.x * s.y + s.y * s.z + s.z * s.x);
}

float Aabb::volume() const noexcept {
  if (empty()) return 0.0f;
  const glm::vec3 s = size();
  return s.x * s.y * s.z;
}

Aabb aabb_from_points(std::span<const glm::vec3> points) noexcept {
  // Plain comparisons (not glm::min) so that the loop vectorises; NaN is tracked separately
  // because min/max comparisons silently drop it.
  float lo[3] = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
                 std::numeric_limits<float>::infinity()};
  float hi[3] = {-lo[0], -lo[1], -lo[2]};
  bool nan_seen = false;
  for (const glm::vec3& p : points) {
    for (int k = 0; k < 3; ++k) {
      const float v = p[k];
      lo[k] = v < lo[k] ? v : lo[k];
      hi[k] = v > hi[k] ? v : hi[k];
      nan_seen |= (v != v);
    }
  }
  if (nan_seen) return nan_box();
  return Aabb{glm::vec3(lo[0], lo[1], lo[2]), glm::vec3(hi[0], hi[1], hi[2])};
}

Aabb merge(const Aabb& a, const Aabb& b) noexcept {
  Aabb r = a;
  r.expand(b);
  return r;
}

Aabb merge(std::span<const Aabb> boxes) noexcept {
  Aabb r;
  for (const Aabb& b : boxes) r.expand(b);
  return r;
}

#if defined(__SSE2__) || defined(_M_X64)

namespace {

// Arvo's sums on SSE registers, one matrix column per register (lanes x, y, z, w; w is the last
// row, computed alongside and dropped). The same operations in the same order as the scalar
// version below, lane by lane: minps(a, b) is a < b ? a : b and maxps(b, a) is a < b ? b : a
// (both return their second operand when unordered), so the results are bit-identical.
// `finite` receives the matrix's and the result's finiteness (one NaN test over all lanes).
inline Aabb transform_sse(const Aabb& box, const glm::mat4& affine, bool& finite) noexcept {
  const __m128 sign = _mm_set1_ps(-0.0f);
  const __m128 c3 = _mm_loadu_ps(&affine[3][0]);
  __m128 lo = c3, hi = c3;
  __m128 magnitude = _mm_andnot_ps(sign, c3);
  // x - x is 0 for a finite x and NaN for NaN or infinity: their sum tests every entry at once.
  __m128 nan_test = _mm_sub_ps(c3, c3);
  for (int j = 0; j < 3; ++j) {
    const __m128 col = _mm_loadu_ps(&affine[j][0]);
    nan_test = _mm_add_ps(nan_test, _mm_sub_ps(col, col));
    const __m128 a = _mm_mul_ps(col, _mm_set1_ps(box.min[j]));
    const __m128 b = _mm_mul_ps(col, _mm_set1_ps(box.max[j]));
    lo = _mm_add_ps(lo, _mm_min_ps(a, b));
    hi = _mm_add_ps(hi, _mm_max_ps(b, a));
    magnitude = _mm_add_ps(magnitude, _mm_max_ps(_mm_andnot_ps(sign, a), _mm_andnot_ps(sign, b)));
  }
  const __m128 pad = _mm_mul_ps(magnitude, _mm_set1_ps(0x1p-20f));
  lo = _mm_sub_ps(lo, pad);
  hi = _mm_add_ps(hi, pad);
  // The result's w lane (the last row's sums) is dropped, so only x, y and z must be finite.
  const __m128 box_test = _mm_add_ps(_mm_sub_ps(lo, lo), _mm_sub_ps(hi, hi));
  const __m128 zero = _mm_setzero_ps();
  finite = _mm_movemask_ps(_mm_cmpeq_ps(nan_test, zero)) == 0xf &&
           (_mm_movemask_ps(_mm_cmpeq_ps(box_test, zero)) & 0x7) == 0x7;
  alignas(16) float l[4], h[4];
  _mm_store_ps(l, lo);
  _mm_store_ps(h, hi);
  return Aabb{glm::vec3(l[0], l[1], l[2]), glm::vec3(h[0], h[1], h[2])};
}

}  // namespace

Aabb transform(const Aabb& box, const glm::mat4& affine) noexcept {
  if (box.empty()) return Aabb{};
  bool finite;
  return transform_sse(box, affine, finite);
}

bool transform_finite(const Aabb& box, const glm::mat4& affine, Aabb& out) noexcept {
  if (box.empty()) return false;
  bool finite;
  out = transform_sse(box, affine, finite);
  return finite;
}

#else

Aabb transform(const Aabb& box, const glm::mat4& affine) noexcept {
  if (box.empty()) return Aabb{};
  // Arvo (Graphics Gems, 1990): each output coordinate is a sum of independent terms
  // m[j][i] * x_j with x_j in [min_j, max_j]; its extremes are the sums of the per-term extremes.
  // Written column by column in straight-line selects (a < b ? a : b is minss), not as an
  // indexed loop: the compiler then emits no data-dependent branches, which mispredicted about
  // half the time on the engine update path (Culler::update transforms every moved object).
  const auto lo_of = [](const glm::vec3& a, const glm::vec3& b) {
    return glm::vec3(a.x < b.x ? a.x : b.x, a.y < b.y ? a.y : b.y, a.z < b.z ? a.z : b.z);
  };
  const auto hi_of = [](const glm::vec3& a, const glm::vec3& b) {
    return glm::vec3(a.x < b.x ? b.x : a.x, a.y < b.y ? b.y : a.y, a.z < b.z ? b.z : a.z);
  };
  const auto reach_of = [](const glm::vec3& a, const glm::vec3& b) {
    const glm::vec3 fa = glm::abs(a), fb = glm::abs(b);
    return glm::vec3(fa.x > fb.x ? fa.x : fb.x, fa.y > fb.y ? fa.y : fb.y, fa.z > fb.z ? fa.z : fb.z);
  };
  glm::vec3 lo(affine[3]);
  glm::vec3 hi(affine[3]);
  glm::vec3 magnitude = glm::abs(glm::vec3(affine[3]));
  for (int j = 0; j < 3; ++j) {
    const glm::vec3 col(affine[j]);
    const glm::vec3 a = col * box.min[j];
    const glm::vec3 b = col * box.max[j];
    lo += lo_of(a, b);
    hi += hi_of(a, b);
    magnitude += reach_of(a, b);
  }
  // Round outward. Our sum (3 products, 3 additions) and anyone else's float evaluation of
  // world * v (glm: 3 products, 3 additions, in another order) each err by at most about
  // 4u * sum|terms| (u = 2^-24), so their difference stays below 8u * sum|terms|: padding by 2^-20
  // relative keeps every float-transformed corner and vertex inside the box.
  const glm::vec3 pad = magnitude * 0x1p-20f;
  return Aabb{lo - pad, hi + pad};
}

bool transform_finite(const Aabb& box, const glm::mat4& affine, Aabb& out) noexcept {
  if (box.empty()) return false;
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) {
      if (!std::isfinite(affine[c][r])) return false;
    }
  }
  out = transform(box, affine);
  return std::isfinite(out.min.x) && std::isfinite(out.min.y) && std::isfinite(out.min.z) &&
         std::isfinite(out.max.x) && std::isfinite(out.max.y) && std::isfinite(out.max.z);
}

#endif

bool contains(const Aabb& box, const glm::vec3& p) noexcept {
  return box.min.x <= p.x && p.x <= box.max.x && box.min.y <= p.y && p.y <= box.max.y && box.min.z <= p.z &&
         p.z <= box.max.z;
}

bool contains(const Aabb& a, const Aabb& b) noexcept {
  if (glm::any(glm::isnan(b.min)) || glm::any(glm::isnan(b.max))) return false;
  if (b.empty()) return true;  // The empty set lies inside every box.
  return a.min.x <= b.min.x && b.max.x <= a.max.x && a.min.y <= b.min.y && b.max.y <= a.max.y &&
         a.min.z <= b.min.z && b.max.z <= a.max.z;
}

bool overlaps(const Aabb& a, const Aabb& b) noexcept {
  return a.min.x <= b.max.x && b.min.x <= a.max.x && a.min.y <= b.max.y && b.min.y <= a.max.y &&
         a.min.z <= b.max.z && b.min.z <= a.max.z;
}

float distance_squared(const Aabb& box, const glm::vec3& p) noexcept {
  if (box.empty()) return std::numeric_limits<float>::infinity();
  float d2 = 0.0f;
  for (int k = 0; k < 3; ++k) {
    const float below = box.min[k] - p[k];
    const float above = p[k] - box.max[k];
    const float d = below > 0.0f ? below : (above > 0.0f ? above : 0.0f);
    d2 += d * d;
  }
  return d2;
}

}  // namespace cullkit
