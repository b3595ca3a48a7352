#pragma once
// Welding by exact position: points with equal coordinates become one vertex (glTF splits
// vertices at normal and UV seams; topology and convexity are decided on the welded mesh).
#include <glm/glm.hpp>

#include <cstdint>
#include <span>
#include <vector>

namespace cullkit {

/// Welds positions[k] for every k: ids[k] = the welded vertex of point k, numbered in the
/// lexicographic (x, y, z) order of the coordinates' values; first[w] = the smallest k with
/// ids[k] == w (first.size() = the number of welded vertices). Equal means exactly equal, with
/// -0 equal to +0; a NaN welds only with the same bit pattern. False (ids, first empty) for
/// 2^32 or more points.
[[nodiscard]] bool weld_points(std::span<const glm::vec3> positions, std::vector<std::uint32_t>& ids,
                               std::vector<std::uint32_t>& first);
/// The same over the corners of an indexed mesh: point k is positions[indices[k]]. False (ids,
/// first empty) when an index is out of range or there are 2^32 or more corners.
[[nodiscard]] bool weld_corners(std::span<const glm::vec3> positions, std::span<const std::uint32_t> indices,
                                std::vector<std::uint32_t>& ids, std::vector<std::uint32_t>& first);

}  // namespace cullkit
