#pragma once
// Internal: the double-precision path of MaskedOcclusionBuffer::draw_clip, for the triangles the
// float span fill does not take (a vertex before the near plane, beyond the guard band, or with
// a coordinate too large for float setup). Homogeneous rasterisation (Olano and Greer 1997): no
// vertex is clipped or divided; the triangle is drawn where it lies beyond the near plane.
#include "masked_tile.hpp"

#include <glm/glm.hpp>

#include <cstdint>

namespace cullkit::detail {

/// What one reference draw did.
enum class MaskedReferenceOutcome : std::uint8_t {
  drawn,       ///< Some pixel square was covered.
  empty,       ///< No pixel square lies wholly inside its part beyond the near plane.
  non_finite,  ///< A vertex coordinate is NaN or infinite: nothing drawn.
};

/// Draws the perspective clip-space triangle v[0..2] into `tiles` beyond the near plane w = near
/// (> 0): every pixel square wholly inside the projection of its part at w >= near gets as lower
/// bound of 1/w the smallest value of its plane over the tile's covered squares. `tiles_touched`
/// counts the tiles changed.
[[nodiscard]] MaskedReferenceOutcome masked_reference_triangle(const glm::vec4* v, const MaskedTiles& tiles,
                                                               double near,
                                                               std::uint64_t& tiles_touched) noexcept;

}  // namespace cullkit::detail
