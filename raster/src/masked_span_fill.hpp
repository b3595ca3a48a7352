#pragma once
// Internal: the span fill of MaskedOcclusionBuffer::draw_clip (perspective). Eight clip-space
// triangles at a time are set up in float exactly as the per-pixel span fill sets them up
// (occlusion_span_fill.hpp, whose error bounds apply unchanged: the same pixel squares are
// proven inside each triangle, the same lower bound of 1/w holds over each), then each tile row
// of 32 x 8 pixels receives the covered squares as a coverage mask at the smallest bound over
// them (masked_tile.hpp). Triangles this path does not take (a vertex before the near plane,
// non-finite, beyond the guard band) go to the double-precision reference
// (masked_reference_triangle.cpp). Compiled once per instruction set, identical results.
#include "masked_tile.hpp"
#include "occlusion_span_fill.hpp"

#include <glm/glm.hpp>

#include <cstdint>

namespace cullkit::detail {

/// What one batch did.
struct MaskedSpanFillResult {
  std::uint32_t reference{0};      ///< Bit l: triangle l is left to the reference.
  std::uint32_t drawn{0};          ///< Triangles this path handled (drawn or rejected).
  std::uint32_t rejected{0};       ///< Of those, the ones that cover no pixel square.
  std::uint64_t tiles_touched{0};  ///< 32 x 8 tiles changed.
};

/// Draws triangles 0..count-1 (count <= 8) of `v` (3 clip vertices each, perspective) into
/// `tiles`; the scalar reference build.
[[nodiscard]] MaskedSpanFillResult masked_span_fill_scalar(const glm::vec4* v, int count,
                                                           const MaskedTiles& tiles) noexcept;
/// The same with SSE4.1 (only call when cpu_has_sse41()); identical results.
[[nodiscard]] MaskedSpanFillResult masked_span_fill_sse41(const glm::vec4* v, int count,
                                                          const MaskedTiles& tiles) noexcept;
/// The same with AVX2 (only call when cpu_has_avx2()); identical results.
[[nodiscard]] MaskedSpanFillResult masked_span_fill_avx2(const glm::vec4* v, int count,
                                                         const MaskedTiles& tiles) noexcept;
/// The same with AVX-512F, sixteen pixel rows per vector (only call when cpu_has_avx512());
/// identical results.
[[nodiscard]] MaskedSpanFillResult masked_span_fill_avx512(const glm::vec4* v, int count,
                                                           const MaskedTiles& tiles) noexcept;

}  // namespace cullkit::detail
