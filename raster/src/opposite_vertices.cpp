// Opposite-vertex adjacency of a triangle list (see occlusion_buffer.hpp): for every edge, the
// third vertex of the one other triangle that shares its two vertex indices, flagged when the
// two traverse it in the same direction; and the same over the mesh welded by exact position.
#include <cullkit/raster/occlusion_buffer.hpp>
#include <cullkit/scene/weld.hpp>

#include <algorithm>
#include <vector>

namespace cullkit {

bool build_opposite_vertices(std::span<const std::uint32_t> indices, std::span<std::uint32_t> opposite) {
  if (indices.size() % 3 != 0 || opposite.size() != indices.size()) return false;
  struct EdgeUse {
    std::uint32_t lo, hi;  // vertex indices, lo <= hi
    std::uint32_t slot;    // 3 * triangle + edge
  };
  std::vector<EdgeUse> uses;
  uses.reserve(indices.size());
  for (std::size_t t = 0; t < indices.size(); t += 3) {
    for (std::size_t e = 0; e < 3; ++e) {
      const std::uint32_t a = indices[t + e], b = indices[t + (e + 1) % 3];
      uses.push_back({std::min(a, b), std::max(a, b), static_cast<std::uint32_t>(t + e)});
    }
  }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& x, const EdgeUse& y) {
    return x.lo != y.lo ? x.lo < y.lo : x.hi != y.hi ? x.hi < y.hi : x.slot < y.slot;
  });
  std::fill(opposite.begin(), opposite.end(), no_opposite_vertex);
  // The vertex of triangle slot / 3 that is not on edge slot % 3.
  const auto third = [&](std::uint32_t slot) { return indices[slot - slot % 3 + (slot % 3 + 2) % 3]; };
  for (std::size_t i = 0; i < uses.size();) {
    std::size_t j = i + 1;
    while (j < uses.size() && uses[j].lo == uses[i].lo && uses[j].hi == uses[i].hi) ++j;
    // Exactly two triangles on a proper (non-degenerate) edge: each sees the other's third vertex.
    if (j - i == 2 && uses[i].lo != uses[i].hi) {
      const std::uint32_t s0 = uses[i].slot, s1 = uses[i + 1].slot;
      const std::uint32_t o0 = third(s1), o1 = third(s0);
      if (o0 != o1) {
        // Consistently oriented neighbours traverse the edge in opposite directions.
        const std::uint32_t from0 = indices[s0], from1 = indices[s1];
        const std::uint32_t flag = from0 == from1 ? opposite_inconsistent : 0u;
        opposite[s0] = o0 | flag;
        opposite[s1] = o1 | flag;
      }
    }
    i = j;
  }
  return true;
}

bool build_welded_opposite_vertices(std::span<const glm::vec3> positions,
                                    std::span<const std::uint32_t> indices,
                                    std::span<std::uint32_t> opposite) {
  if (indices.size() % 3 != 0 || opposite.size() != indices.size()) return false;
  for (const std::uint32_t i : indices) {
    if (i >= positions.size()) return false;
  }
  // Each vertex replaced by the first vertex at its position: the table over those indices is
  // the welded one, and its entries are vertices of the mesh already.
  std::vector<std::uint32_t> welded, first;
  if (!weld_points(positions, welded, first)) return false;
  std::vector<std::uint32_t> representative(indices.size());
  for (std::size_t k = 0; k < indices.size(); ++k) representative[k] = first[welded[indices[k]]];
  return build_opposite_vertices(representative, opposite);
}

}  // namespace cullkit
