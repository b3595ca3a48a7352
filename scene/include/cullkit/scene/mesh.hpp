#pragma once
// Shared-vertex triangle meshes. A Mesh is a glTF mesh: a list of primitives, each an indexed
// triangle list with its own material flags. Winding: counter-clockwise is the front face.
#include <glm/glm.hpp>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace cullkit {

/// One indexed triangle list (a glTF primitive after strips/fans became lists).
struct Primitive {
  std::vector<glm::vec3> positions;     ///< Vertex positions, local space.
  std::vector<glm::vec3> normals;       ///< Optional per-vertex normals (empty or positions.size()).
  std::vector<std::uint32_t> indices;   ///< 3 per triangle, each < positions.size().
  std::int32_t material{-1};            ///< glTF material index, -1 for none.
  bool double_sided{false};             ///< Material doubleSided flag: never backface culled.
  glm::vec4 base_color{0.8f, 0.8f, 0.8f, 1.0f};  ///< Material base colour (linear RGBA).
  bool closed{false};          ///< Set by update_topology(): closed 2-manifold (welded by position).
  bool backface_safe{false};   ///< closed && consistently oriented && !double_sided.
  /// Closed, consistently oriented and outward (Topology::outward), either sidedness: seen from
  /// outside, its back faces are hidden by its own front faces (the occlusion stage's
  /// self-occlusion test).
  bool solid{false};

  /// Number of triangles (indices.size() / 3).
  [[nodiscard]] std::size_t triangle_count() const noexcept { return indices.size() / 3; }
};

/// A named list of primitives (glTF mesh).
struct Mesh {
  std::string name;                  ///< Name (may be empty).
  std::vector<Primitive> primitives; ///< Primitives.

  /// Total triangles over all primitives.
  [[nodiscard]] std::size_t triangle_count() const noexcept;
  /// Total vertices over all primitives.
  [[nodiscard]] std::size_t vertex_count() const noexcept;
  /// True when every primitive is closed (and there is at least one).
  [[nodiscard]] bool closed() const noexcept;
};

/// Converts a triangle strip (glTF mode 5) to a list, flipping every other triangle so all keep
/// the strip's winding; degenerate triangles (repeated index) are dropped.
[[nodiscard]] std::vector<std::uint32_t> strip_to_list(std::span<const std::uint32_t> strip);
/// Converts a triangle fan (glTF mode 6) to a list with the fan's winding.
[[nodiscard]] std::vector<std::uint32_t> fan_to_list(std::span<const std::uint32_t> fan);
/// Computes smooth vertex normals (area-weighted) into p.normals.
void compute_vertex_normals(Primitive& p);
/// Fills p.closed and p.backface_safe from a halfedge analysis of p (welded by exact position).
void update_topology(Primitive& p);

}  // namespace cullkit
