#pragma once
// Internal: the batched rejection prefilter of OcclusionBuffer::draw_clip. Eight triangles at a
// time, in float, it proves which of them the double-precision reference (draw_triangle) would
// reject as covering no pixel square: those lying wholly beyond the near plane whose screen
// projection is less than a pixel wide or tall, has less than twice a unit square's area, or is
// less than a pixel high (no triangle without neighbours encloses a unit square then). Every
// float value carries a bound of its distance to the reference's double value, and a lane is
// rejected only when the test holds for every value within those bounds; every other lane goes
// to the reference, so the buffer and counters are identical with or without the prefilter.
#include <glm/glm.hpp>

#include <cstdint>

namespace cullkit::detail {

/// Triangles per prefilter batch.
inline constexpr int occlusion_prefilter_lanes = 8;

/// What the prefilter needs of the buffer: half its size in pixels and the float near bound.
struct OcclusionPrefilterParams {
  float half_width;   ///< Width / 2 (exact in float for widths up to 4096).
  float half_height;  ///< Height / 2.
  float near_w;       ///< A float >= the reference's tightened near plane: w >= near_w is beyond it.
};

/// Bit l set when triangle l of `v` (3 encoded clip vertices each, 8 triangles) needs the
/// reference; clear when the reference certainly rejects it. Baseline build.
[[nodiscard]] std::uint32_t occlusion_prefilter(const glm::vec4* v,
                                                const OcclusionPrefilterParams& p) noexcept;
/// The same, compiled with -mavx2 (only call when cpu_has_avx2()); identical results.
[[nodiscard]] std::uint32_t occlusion_prefilter_avx2(const glm::vec4* v,
                                                     const OcclusionPrefilterParams& p) noexcept;

}  // namespace cullkit::detail
