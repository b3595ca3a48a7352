#pragma once
// Internal: the body of the occlusion prefilter (occlusion_prefilter.hpp), written as loops over
// the lanes of a batch so that each translation unit including it vectorises it for its own
// instruction set. Included inside an anonymous namespace.
//
// Error bounds (u = 2^-24, the unit roundoff of float). Screen x = (x (1 / w) + 1) W / 2 rounds
// four times in float (the reciprocal, the product, the sum, the product; W / 2 is exact), so
// with q = x / w it is within 4.01 u (|q| + 1) W / 2 of the exact value, and the reference's
// double value is within 2^-50 of that relative: the bound `d` below, 2^-20 (|q| + 1) W / 2,
// leaves a factor 3.9. A
// difference of two coordinates is then within 2 d plus its own rounding (u |value|, taken as
// 2^-22 |value| to cover the reference's subtraction too); a product of two such differences a, b
// with bounds ea, eb is within |a| eb + |b| ea + ea eb plus its rounding. Comparisons are written
// so that NaN (from infinite or NaN input) never rejects.

inline std::uint32_t prefilter_lanes(const glm::vec4* v, const OcclusionPrefilterParams& p) noexcept {
  constexpr int L = occlusion_prefilter_lanes;
  constexpr float coord_rel = 1.0f / 1048576.0f;    // 2^-20
  constexpr float diff_rel = 1.0f / 4194304.0f;     // 2^-22
  constexpr float product_rel = 1.0f / 2097152.0f;  // 2^-21
  float sx[3][L], sy[3][L], d[L];
  bool beyond[L];
  for (int l = 0; l < L; ++l) {
    d[l] = 0.0f;
    beyond[l] = true;
  }
  for (int k = 0; k < 3; ++k) {
    for (int l = 0; l < L; ++l) {
      const glm::vec4& c = v[3 * l + k];
      const float iw = 1.0f / c.w;
      const float qx = c.x * iw, qy = c.y * iw;
      sx[k][l] = (qx + 1.0f) * p.half_width;
      sy[k][l] = (1.0f - qy) * p.half_height;
      const float dx = coord_rel * (std::fabs(qx) + 1.0f) * p.half_width;
      const float dy = coord_rel * (std::fabs(qy) + 1.0f) * p.half_height;
      d[l] = std::max(d[l], std::max(dx, dy));
      // False for NaN: such a lane goes to the reference.
      beyond[l] = beyond[l] && c.w >= p.near_w;
    }
  }
  std::uint32_t needs_reference = 0;
  for (int l = 0; l < L; ++l) {
    const float e2 = 2.0f * d[l];
    const float xmin = std::min({sx[0][l], sx[1][l], sx[2][l]}),
                xmax = std::max({sx[0][l], sx[1][l], sx[2][l]});
    const float ymin = std::min({sy[0][l], sy[1][l], sy[2][l]}),
                ymax = std::max({sy[0][l], sy[1][l], sy[2][l]});
    // Upper bounds of the reference's extents, twice area and the lower bound of its longest side.
    const float width = (xmax - xmin) * (1.0f + diff_rel) + e2;
    const float height = (ymax - ymin) * (1.0f + diff_rel) + e2;
    const float a = sx[1][l] - sx[0][l], b = sy[2][l] - sy[0][l];
    const float c = sy[1][l] - sy[0][l], e = sx[2][l] - sx[0][l];
    const float ea = e2 + diff_rel * std::fabs(a), eb = e2 + diff_rel * std::fabs(b);
    const float ec = e2 + diff_rel * std::fabs(c), ee = e2 + diff_rel * std::fabs(e);
    const float ab = a * b, ce = c * e;
    const float area2 =
        std::fabs(ab - ce) * (1.0f + product_rel) + product_rel * (std::fabs(ab) + std::fabs(ce)) +
        (std::fabs(a) * eb + std::fabs(b) * ea + ea * eb) + (std::fabs(c) * ee + std::fabs(e) * ec + ec * ee);
    float longest2 = 0.0f;
    for (int k = 0; k < 3; ++k) {
      const float dx = sx[(k + 1) % 3][l] - sx[k][l], dy = sy[(k + 1) % 3][l] - sy[k][l];
      const float lx = std::max(std::fabs(dx) * (1.0f - diff_rel) - e2, 0.0f);
      const float ly = std::max(std::fabs(dy) * (1.0f - diff_rel) - e2, 0.0f);
      longest2 = std::max(longest2, (lx * lx + ly * ly) * (1.0f - product_rel));
    }
    // The reference's tests: extent < 1 in x or y, twice area < 4, or (height < 1) area2^2 < longest2.
    const bool rejected = beyond[l] && (width < 1.0f || height < 1.0f || area2 < 4.0f ||
                                        area2 * area2 * (1.0f + product_rel) < longest2);
    needs_reference |= static_cast<std::uint32_t>(!rejected) << l;
  }
  return needs_reference;
}
