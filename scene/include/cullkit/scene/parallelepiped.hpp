#pragma once
// Parallelepipeds: a box under an affine map, in double, padded for the rounding of the float
// transforms that place geometry in the world (occludee footprints, OcclusionBuffer).
#include <cullkit/scene/aabb.hpp>
#include <cullkit/scene/obb.hpp>

#include <glm/glm.hpp>

#include <optional>

namespace cullkit {

/// The set {centre + half_edges * t : |t_i| <= 1}: the columns of `half_edges` are half edge
/// vectors (any directions, not necessarily orthogonal).
struct Parallelepiped {
  glm::dvec3 centre{0.0};      ///< Centre.
  glm::dmat3 half_edges{0.0};  ///< Half edge vectors as columns.
};

/// The image of the box `local` under the affine `world` (last row ignored), with each half edge
/// lengthened so that every face moves out by at least 2^-18 of the magnitudes involved (the
/// box's world coordinates plus its local coordinates times the map's largest column norm): it
/// then holds float(world * p) for every p in `local`, i.e. geometry placed by a float
/// transform, as a renderer or Embree computes it, lies inside. Empty for an empty or non-finite
/// box, a singular or non-finite matrix, or a frame so sheared that two faces meet at under ~0.6
/// degrees. Allocates nothing.
[[nodiscard]] std::optional<Parallelepiped> padded_image(const Obb& local, const glm::mat4& world) noexcept;
/// padded_image() of an axis-aligned box (axes = the local axes).
[[nodiscard]] std::optional<Parallelepiped> padded_image(const Aabb& local, const glm::mat4& world) noexcept;
/// True when p lies in the closed parallelepiped (solved for t in double; false when singular).
[[nodiscard]] bool contains(const Parallelepiped& box, const glm::dvec3& p) noexcept;

}  // namespace cullkit
