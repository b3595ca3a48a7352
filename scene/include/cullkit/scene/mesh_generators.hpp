#pragma once
// Procedural meshes: closed, consistently oriented (counter-clockwise outward) unless stated.
#include <cullkit/scene/mesh.hpp>

#include <glm/glm.hpp>

namespace cullkit {

/// The five platonic solids (Schläfli symbols {3,3}, {4,3}, {3,4}, {5,3}, {3,5}).
enum class PlatonicSolid { tetrahedron, cube, octahedron, dodecahedron, icosahedron };

/// A platonic solid with circumradius 1, triangulated (quads and pentagons fanned); the
/// unwelded polygon counts are in platonic_counts().
[[nodiscard]] Primitive make_platonic(PlatonicSolid solid);
/// V, E, F of a polyhedron with polygonal (not triangulated) faces.
struct PolyhedronCounts { int vertices, edges, faces; };
/// Counts from the Schläfli symbol {p,q}: F = 4q/(4-(p-2)(q-2)), E = pF/2, V = pF/q.
[[nodiscard]] PolyhedronCounts platonic_counts(PlatonicSolid solid) noexcept;
/// Axis-aligned box centred at the origin with the given half extents: 12 triangles and 24
/// vertices (4 per face, face normals, so it shades flat; corners coincide for welding).
[[nodiscard]] Primitive make_box(const glm::vec3& half_extents);
/// UV sphere: `slices` around (>= 3), `stacks` from pole to pole (>= 2), closed.
[[nodiscard]] Primitive make_uv_sphere(float radius, int slices, int stacks);
/// Torus in the xz-plane (genus 1): major radius R, minor radius r, segment counts >= 3.
[[nodiscard]] Primitive make_torus(float major_radius, float minor_radius, int major_segments, int minor_segments);
/// Open grid in the xz-plane, facing +y, of nx * nz quads covering [-sx/2, sx/2] x [-sz/2, sz/2].
[[nodiscard]] Primitive make_grid(int nx, int nz, float size_x, float size_z);

}  // namespace cullkit
