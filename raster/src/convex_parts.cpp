// build_convex_parts(): a mesh made of several separate closed convex solids (a building with a
// setback: two stacked boxes in one primitive) split into its connected parts, each prepared
// for draw_convex(). Drawing every part as a solid is conservative because each part is (see
// occlusion_convex.cpp: every point of a closed convex part is hidden, whatever else is drawn),
// and it costs one setup per part instead of one per triangle.
#include <cullkit/raster/occlusion_buffer.hpp>
#include <cullkit/scene/union_find.hpp>
#include <cullkit/scene/weld.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace cullkit {
namespace {

// More parts than this and the per-part setups cost about what the triangles do.
constexpr std::size_t max_parts = 16;

}  // namespace

bool build_convex_parts(std::span<const glm::vec3> positions, std::span<const std::uint32_t> indices,
                        std::vector<glm::vec3>& vertices, std::vector<std::uint32_t>& planes,
                        std::vector<std::uint32_t>& vertex_begin, std::vector<std::uint32_t>& plane_begin) {
  std::vector<std::uint32_t> adjacent;
  return build_convex_parts(positions, indices, vertices, planes, vertex_begin, plane_begin, adjacent);
}

bool build_convex_parts(std::span<const glm::vec3> positions, std::span<const std::uint32_t> indices,
                        std::vector<glm::vec3>& vertices, std::vector<std::uint32_t>& planes,
                        std::vector<std::uint32_t>& vertex_begin, std::vector<std::uint32_t>& plane_begin,
                        std::vector<std::uint32_t>& adjacent) {
  adjacent.clear();
  vertices.clear();
  planes.clear();
  vertex_begin.assign(1, 0);
  plane_begin.assign(1, 0);
  const std::size_t triangles = indices.size() / 3;
  if (indices.size() % 3 != 0 || triangles < 8) return false;  // two parts need 4 triangles each
  for (const std::uint32_t i : indices) {
    if (i >= positions.size()) return false;
    const glm::vec3& p = positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return false;
  }
  // Weld by exact position, as build_convex_occluder() does, so that parts joined only through
  // duplicated vertices (split normals) stay one part: every corner's triangle joins the
  // triangle of the first corner at the same position.
  std::vector<std::uint32_t> welded, first;
  if (!weld_corners(positions, indices, welded, first)) return false;
  DisjointSets sets(triangles);
  for (std::size_t k = 0; k < indices.size(); ++k)
    sets.unite(static_cast<std::uint32_t>(k / 3), first[welded[k]] / 3);
  // Parts in the order of their first triangle; each part's triangles keep their order.
  std::vector<std::uint32_t> part_of(triangles), part_roots;
  for (std::uint32_t t = 0; t < triangles; ++t) {
    const std::uint32_t r = sets.find(t);
    const auto it = std::find(part_roots.begin(), part_roots.end(), r);
    if (it == part_roots.end()) {
      if (part_roots.size() == max_parts) return false;
      part_roots.push_back(r);
    }
    part_of[t] =
        static_cast<std::uint32_t>(std::find(part_roots.begin(), part_roots.end(), r) - part_roots.begin());
  }
  if (part_roots.size() < 2) return false;  // one part: build_convex_occluder() decides it
  std::vector<std::uint32_t> part_indices;
  std::vector<glm::vec3> part_vertices;
  std::vector<std::uint32_t> part_planes, part_adjacent;
  for (std::uint32_t part = 0; part < part_roots.size(); ++part) {
    part_indices.clear();
    for (std::uint32_t t = 0; t < triangles; ++t) {
      if (part_of[t] == part)
        part_indices.insert(part_indices.end(), indices.begin() + 3 * t, indices.begin() + 3 * t + 3);
    }
    if (!build_convex_occluder(positions, part_indices, part_vertices, part_planes, part_adjacent)) {
      vertices.clear();
      planes.clear();
      adjacent.clear();
      vertex_begin.assign(1, 0);
      plane_begin.assign(1, 0);
      return false;
    }
    vertices.insert(vertices.end(), part_vertices.begin(), part_vertices.end());
    planes.insert(planes.end(), part_planes.begin(), part_planes.end());
    adjacent.insert(adjacent.end(), part_adjacent.begin(), part_adjacent.end());
    vertex_begin.push_back(static_cast<std::uint32_t>(vertices.size()));
    plane_begin.push_back(static_cast<std::uint32_t>(planes.size()));
  }
  return true;
}

}  // namespace cullkit
