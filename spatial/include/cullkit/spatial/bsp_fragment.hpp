#pragma once
// A piece of an input triangle produced by a geometry BSP built with
// BspConfig::split_triangles: the part of the source triangle inside one BSP cell (or lying in one
// node's plane). The fragments of a triangle tile it (same plane, same winding, areas summing to
// the source's area up to dropped slivers), so drawing fragments instead of triangles draws the
// same surface, in an order that is exact from any eye.
#include <cullkit/spatial/primitive.hpp>

#include <glm/glm.hpp>

#include <array>
#include <cstdint>

namespace cullkit {

/// One fragment of a source triangle (world space, winding of the source).
struct BspFragment {
  std::array<glm::vec3, 3> corners{};  ///< Vertices in world units (counter-clockwise as the source).
  PrimitiveId source{0};               ///< Index of the source triangle in the build mesh.
  std::uint32_t exact{1};              ///< 1 when the painter's order is exact for this fragment: it
                                       ///< is alone in its leaf, coplanar with every fragment
                                       ///< beside it, or in a convex leaf; 0 when a depth or
                                       ///< budget limit left it in a leaf with other fragments in
                                       ///< storage order. 32-bit so the struct has no padding.
};

}  // namespace cullkit
