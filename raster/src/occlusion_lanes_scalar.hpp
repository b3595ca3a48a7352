#pragma once
// Internal: the 8-lane float type V of the span kernels (occlusion_span_fill_kernel.hpp,
// masked_span_fill_kernel.hpp), plain loops over the eight lanes, each the IEEE float operation with x86 min
// / max semantics (the reference the SIMD builds match bit for bit). Its operations are those the kernels
// list; include it inside an anonymous namespace, so each unit has its own copy built with its own flags.

struct V {
  static constexpr int lanes = 8;  // one per triangle in the setup, one per pixel row in the spans
  using mask = std::uint32_t;      // bit l = lane l
  float v[8];
  static V splat(float f) noexcept {
    V r;
    for (float& x : r.v) x = f;
    return r;
  }
  static V ramp(float base) noexcept {
    V r;
    for (int l = 0; l < 8; ++l) r.v[l] = base + static_cast<float>(l);
    return r;
  }
  static V gather(const float* base, int stride) noexcept {
    V r;
    for (int l = 0; l < 8; ++l) r.v[l] = base[l * stride];
    return r;
  }
  static V load(const float* p) noexcept {
    V r;
    for (int l = 0; l < 8; ++l) r.v[l] = p[l];
    return r;
  }
  static mask first(int count) noexcept { return count >= 8 ? 0xffu : (1u << count) - 1u; }
  void store(float* p) const noexcept {
    for (int l = 0; l < 8; ++l) p[l] = v[l];
  }
};

template <class F>
inline V map(V a, V b, F f) noexcept {
  V r;
  for (int l = 0; l < 8; ++l) r.v[l] = f(a.v[l], b.v[l]);
  return r;
}
template <class F>
inline std::uint32_t compare(V a, V b, F f) noexcept {
  std::uint32_t m = 0;
  for (int l = 0; l < 8; ++l) m |= static_cast<std::uint32_t>(f(a.v[l], b.v[l])) << l;
  return m;
}
inline V operator+(V a, V b) noexcept {
  return map(a, b, [](float x, float y) { return x + y; });
}
inline V operator-(V a, V b) noexcept {
  return map(a, b, [](float x, float y) { return x - y; });
}
inline V operator*(V a, V b) noexcept {
  return map(a, b, [](float x, float y) { return x * y; });
}
inline V operator/(V a, V b) noexcept {
  return map(a, b, [](float x, float y) { return x / y; });
}
// x86 MINPS / MAXPS: the second operand unless the first is strictly smaller / larger.
inline V min(V a, V b) noexcept {
  return map(a, b, [](float x, float y) { return x < y ? x : y; });
}
inline V max(V a, V b) noexcept {
  return map(a, b, [](float x, float y) { return x > y ? x : y; });
}
inline V abs(V a) noexcept {
  return map(a, a, [](float x, float) { return std::fabs(x); });
}
inline V ceil(V a) noexcept {
  return map(a, a, [](float x, float) { return std::ceil(x); });
}
inline V floor(V a) noexcept {
  return map(a, a, [](float x, float) { return std::floor(x); });
}
inline std::uint32_t ge(V a, V b) noexcept {
  return compare(a, b, [](float x, float y) { return x >= y; });
}
inline std::uint32_t gt(V a, V b) noexcept {
  return compare(a, b, [](float x, float y) { return x > y; });
}
inline std::uint32_t le(V a, V b) noexcept {
  return compare(a, b, [](float x, float y) { return x <= y; });
}
inline std::uint32_t lt(V a, V b) noexcept {
  return compare(a, b, [](float x, float y) { return x < y; });
}
inline std::uint32_t mand(std::uint32_t a, std::uint32_t b) noexcept {
  return a & b;
}
inline std::uint32_t mor(std::uint32_t a, std::uint32_t b) noexcept {
  return a | b;
}
inline std::uint32_t bits(std::uint32_t m) noexcept {
  return m;
}
inline V select(std::uint32_t m, V a, V b) noexcept {
  V r;
  for (int l = 0; l < 8; ++l) r.v[l] = ((m >> l) & 1u) ? a.v[l] : b.v[l];
  return r;
}
inline float reduce_min(V a) noexcept {
  float m = a.v[0];
  for (int l = 1; l < 8; ++l) m = a.v[l] < m ? a.v[l] : m;
  return m;
}
inline float reduce_max(V a) noexcept {
  float m = a.v[0];
  for (int l = 1; l < 8; ++l) m = a.v[l] > m ? a.v[l] : m;
  return m;
}
