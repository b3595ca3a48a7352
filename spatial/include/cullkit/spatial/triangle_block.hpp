#pragma once
// The triangle storage of the ray layouts (RayBvh, RayKdTree): four triangles in SoA form, so
// the watertight edge test runs 4-wide, with their ids beside them (a hit reads no other array).
#include <cullkit/spatial/primitive.hpp>

namespace cullkit {

/// Four triangles in SoA form plus their ids (160 bytes): corner k of lane i is (v[k][0][i],
/// v[k][1][i], v[k][2][i]). Unused lanes of a leaf's last block hold NaN vertices (never hit) and
/// id RayHit::none.
struct alignas(16) TriangleBlock {
  /// Corners a, b, c by axis and lane.
  float v[3][3][4];
  /// Triangle id (index into the mesh) by lane.
  PrimitiveId id[4];
};

}  // namespace cullkit
