#pragma once
// A box inside the solid a closed triangle mesh bounds: a cheap conservative occluder for a
// dense closed mesh (everything behind a point of the box is hidden by the mesh's surface when
// the eye is outside the mesh).
#include <cullkit/scene/aabb.hpp>

#include <glm/glm.hpp>

#include <cstdint>
#include <optional>
#include <span>

namespace cullkit {

/// An axis-aligned box (local space) every point of which has a non-zero winding number with
/// respect to the closed, consistently oriented mesh (positions, indices): its centre's winding
/// number (solid angles summed in double) is non-zero and no triangle meets the box (separating
/// axes in double against the box widened by 1e-6 of the coordinates' magnitude), so the winding
/// number is that of the centre throughout. Of the boxes c + s (B - c), with B the mesh's bounding
/// box and c its centre or its vertices' mean, the largest found by bisection on s in (0, 1],
/// rounded inward to float. nullopt when neither centre is inside (a torus), a box would be
/// thinner than 1/64 of B, or the input has no triangle, an index out of range or a non-finite
/// position. The mesh's closedness and orientation are the caller's to check
/// (Primitive::solid); O(triangles x 14) work, once per mesh.
[[nodiscard]] std::optional<Aabb> inner_box(std::span<const glm::vec3> positions,
                                            std::span<const std::uint32_t> indices);

}  // namespace cullkit
