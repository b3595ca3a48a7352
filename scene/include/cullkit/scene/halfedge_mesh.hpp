#pragma once
// Halfedge structure over an indexed triangle list: topology queries and the checks that decide
// whether a mesh may be backface culled.
#include <glm/glm.hpp>

#include <cstdint>
#include <span>
#include <vector>

namespace cullkit {

/// Topological facts about a triangle mesh.
struct Topology {
  std::size_t vertices{0};        ///< V: distinct (welded) vertices referenced by faces.
  std::size_t edges{0};           ///< E: undirected edges.
  std::size_t faces{0};           ///< F: non-degenerate triangles.
  std::size_t boundary_edges{0};  ///< Edges with one incident face.
  std::size_t non_manifold_edges{0};  ///< Edges with more than two incident faces.
  bool manifold{false};           ///< Every edge has 1 or 2 faces and every vertex one fan.
  bool closed{false};             ///< Manifold with no boundary edge.
  bool consistently_oriented{false};  ///< Every interior edge is used once in each direction.
  int euler_characteristic{0};    ///< V - E + F.
  int genus{-1};                  ///< (2 - chi) / 2 per closed connected component sum; -1 if not closed.
  std::size_t components{0};      ///< Connected components.
  /// Closed, consistently oriented, and every connected component bounds a clearly positive signed
  /// volume (its face normals point out of the solid; false without positions).
  bool outward{false};
};

/// Halfedge mesh: halfedge h goes from vertex origin(h) to origin(next(h)); twin(h) is the
/// opposite halfedge or `invalid` on a boundary.
class HalfedgeMesh {
 public:
  static constexpr std::uint32_t invalid = 0xffffffffu;  ///< Missing twin / index.

  /// Builds from a triangle list. Vertices are welded by exact position when `positions` is
  /// non-empty (glTF splits vertices at seams), otherwise indices are used as they are.
  /// Degenerate triangles (two equal welded vertices) are skipped.
  static HalfedgeMesh build(std::span<const glm::vec3> positions, std::span<const std::uint32_t> indices);

  /// Number of halfedges (3 per face).
  [[nodiscard]] std::size_t halfedge_count() const noexcept { return origin_.size(); }
  /// Number of faces.
  [[nodiscard]] std::size_t face_count() const noexcept { return origin_.size() / 3; }
  /// Welded vertex a halfedge starts at.
  [[nodiscard]] std::uint32_t origin(std::uint32_t h) const noexcept { return origin_[h]; }
  /// Opposite halfedge, or invalid on a boundary (or non-manifold) edge.
  [[nodiscard]] std::uint32_t twin(std::uint32_t h) const noexcept { return twin_[h]; }
  /// Next halfedge around the same face.
  [[nodiscard]] static std::uint32_t next(std::uint32_t h) noexcept { return h - h % 3 + (h + 1) % 3; }
  /// Topology summary (Euler characteristic, genus, closedness, orientation).
  [[nodiscard]] const Topology& topology() const noexcept { return topology_; }

 private:
  std::vector<std::uint32_t> origin_;
  std::vector<std::uint32_t> twin_;
  Topology topology_;
};

}  // namespace cullkit
