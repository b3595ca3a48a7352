#pragma once
// A convex polytope inside the solid a closed triangle mesh bounds: the cheap occluder of a dense
// closed mesh (everything behind a point of it is hidden by the mesh's surface when the eye is
// outside the mesh), tighter than inner_box() on round shapes: a sphere's inner box with cut
// corners has about 0.82 of the sphere's mean projected area, its inscribed cube 0.64.
#include <glm/glm.hpp>

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace cullkit {

/// A closed convex triangle mesh in the input's (local) space, counter-clockwise seen from outside.
struct InnerPolytope {
  std::vector<glm::vec3> positions;    ///< 8 vertices (a box) or 24 (a box with its corners cut).
  std::vector<std::uint32_t> indices;  ///< 12 or 44 triangles.
  float corner_cut{0.0f};              ///< t: each corner is cut at t times the half extents along its edges.
};

/// The box c + s H [-1, 1]^3 (H the mesh's bounding-box half extents, c the bounding box's centre
/// or the vertices' mean) with its eight corners cut off by the planes through the points t H from
/// each corner along its three edges (t in {0, 0.25, 0.5, 0.65, 0.8}), every point of which has a
/// non-zero winding number with respect to the closed, consistently oriented mesh: c's winding
/// number (solid angles summed in double) is non-zero and no triangle meets the polytope widened
/// by 1e-6 of the coordinates' magnitude (the 35 separating axes of a triangle and this polytope,
/// Gottschalk, Lin and Manocha 1996, in double). For each (c, t) the largest s in [1/64, 1], of
/// those the one of largest surface area (4x the mean projected area, Cauchy). Vertices are
/// rounded to the nearest float: they move by less than the widening, so the float polytope lies
/// in the tested one. nullopt when neither centre is inside (a torus), every polytope would be
/// thinner than 1/64 of the bounding box, or the input has no triangle, an index out of range or a
/// non-finite position. The mesh's closedness and orientation are the caller's to check
/// (Primitive::solid). O(triangles x 35 x 2) work, once per mesh.
[[nodiscard]] std::optional<InnerPolytope> inner_polytope(std::span<const glm::vec3> positions,
                                                          std::span<const std::uint32_t> indices);

}  // namespace cullkit
