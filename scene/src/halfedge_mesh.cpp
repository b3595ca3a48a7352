// Halfedge construction and topology analysis. Everything is sort-based (no hashing) so the result
// is deterministic and O(n log n) in the number of triangles.
#include <cullkit/scene/halfedge_mesh.hpp>
#include <cullkit/scene/union_find.hpp>
#include <cullkit/scene/weld.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace cullkit {

HalfedgeMesh HalfedgeMesh::build(std::span<const glm::vec3> positions,
                                 std::span<const std::uint32_t> indices) {
  HalfedgeMesh m;
  Topology& t = m.topology_;

  // 1. Welded vertex ids and the non-degenerate faces.
  std::vector<std::uint32_t> welded;
  std::uint32_t id_bound = 0;
  std::vector<std::uint32_t> raw_ids;  // sorted distinct indices when not welding
  const bool weld = !positions.empty();
  if (weld) {
    std::vector<std::uint32_t> first;
    if (!weld_points(positions, welded, first)) return m;  // 2^32 or more vertices: no surface
    id_bound = static_cast<std::uint32_t>(first.size());
  } else {
    // Compact the raw indices (they may be sparse or huge) to 0..distinct-1.
    std::vector<std::uint32_t> distinct(indices.begin(), indices.end());
    std::sort(distinct.begin(), distinct.end());
    distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
    raw_ids = std::move(distinct);
    id_bound = static_cast<std::uint32_t>(raw_ids.size());
  }
  const std::size_t triangle_count = indices.size() / 3;
  m.origin_.reserve(triangle_count * 3);
  for (std::size_t f = 0; f < triangle_count; ++f) {
    std::uint32_t v[3];
    bool valid = true;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t i = indices[f * 3 + static_cast<std::size_t>(k)];
      if (weld) {
        if (i >= positions.size()) {
          valid = false;  // out-of-range index: not part of the surface (loaders reject these)
          break;
        }
        v[k] = welded[i];
      } else {
        v[k] =
            static_cast<std::uint32_t>(std::lower_bound(raw_ids.begin(), raw_ids.end(), i) - raw_ids.begin());
      }
    }
    if (!valid || v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) continue;
    m.origin_.insert(m.origin_.end(), v, v + 3);
  }
  const std::size_t halfedges = m.origin_.size();
  t.faces = halfedges / 3;
  m.twin_.assign(halfedges, invalid);

  // 2. Used vertices.
  std::vector<std::uint8_t> used(id_bound, 0);
  for (std::uint32_t v : m.origin_) used[v] = 1;
  t.vertices = static_cast<std::size_t>(std::count(used.begin(), used.end(), std::uint8_t{1}));

  // 3. Undirected edges: sort halfedges by (min, max) vertex pair, then each run is one edge.
  auto edge_key = [&](std::uint32_t h) {
    const std::uint64_t a = m.origin_[h], b = m.origin_[next(h)];
    return a < b ? (a << 32 | b) : (b << 32 | a);
  };
  std::vector<std::uint32_t> by_edge(halfedges);
  std::iota(by_edge.begin(), by_edge.end(), 0u);
  std::sort(by_edge.begin(), by_edge.end(), [&](std::uint32_t a, std::uint32_t b) {
    const std::uint64_t ka = edge_key(a), kb = edge_key(b);
    return ka != kb ? ka < kb : a < b;
  });

  DisjointSets corners(halfedges);    // corner h = (face of h, origin(h)); joined across edges
  DisjointSets components(id_bound);  // welded vertices joined by edges
  bool oriented = true;
  std::vector<std::uint32_t> edge_rep;  // one halfedge per undirected edge (for component counts)
  for (std::size_t i = 0; i < halfedges;) {
    std::size_t j = i + 1;
    const std::uint64_t k = edge_key(by_edge[i]);
    while (j < halfedges && edge_key(by_edge[j]) == k) ++j;
    const std::size_t incident = j - i;
    edge_rep.push_back(by_edge[i]);
    const std::uint32_t h0 = by_edge[i];
    components.unite(m.origin_[h0], m.origin_[next(h0)]);
    if (incident == 1) {
      ++t.boundary_edges;
    } else if (incident > 2) {
      ++t.non_manifold_edges;
    } else {
      const std::uint32_t h1 = by_edge[i + 1];
      // The two faces meet at both endpoints of the edge: their corners there lie in one fan.
      const bool opposite = m.origin_[h0] != m.origin_[h1];
      if (opposite) {
        m.twin_[h0] = h1;
        m.twin_[h1] = h0;
        corners.unite(h0, next(h1));
        corners.unite(h1, next(h0));
      } else {
        oriented = false;  // both faces traverse the edge in the same direction
        corners.unite(h0, h1);
        corners.unite(next(h0), next(h1));
      }
    }
    i = j;
  }
  t.edges = edge_rep.size();
  t.euler_characteristic =
      static_cast<int>(t.vertices) - static_cast<int>(t.edges) + static_cast<int>(t.faces);

  // 4. Vertex manifoldness: the corners around each vertex must form exactly one fan, so the number
  // of distinct corner sets equals the number of used vertices.
  bool vertex_manifold = true;
  if (t.non_manifold_edges == 0) {
    std::size_t fans = 0;
    for (std::uint32_t h = 0; h < halfedges; ++h) {
      if (corners.find(h) == h) ++fans;
    }
    vertex_manifold = fans == t.vertices;
  }
  t.manifold = t.faces > 0 && t.non_manifold_edges == 0 && vertex_manifold;
  t.closed = t.manifold && t.boundary_edges == 0;
  t.consistently_oriented = t.faces > 0 && oriented && t.non_manifold_edges == 0;

  // 5. Components and genus: chi_c = V_c - E_c + F_c per component, genus_c = (2 - chi_c) / 2.
  std::vector<int> chi(id_bound, 0);
  std::vector<std::uint8_t> is_root(id_bound, 0);
  for (std::uint32_t v = 0; v < id_bound; ++v) {
    if (!used[v]) continue;
    const std::uint32_t r = components.find(v);
    chi[r] += 1;
    if (!is_root[r]) {
      is_root[r] = 1;
      ++t.components;
    }
  }
  for (std::uint32_t h : edge_rep) chi[components.find(m.origin_[h])] -= 1;
  for (std::size_t f = 0; f < t.faces; ++f) chi[components.find(m.origin_[f * 3])] += 1;
  t.genus = -1;
  if (t.closed) {
    int genus = 0;
    bool orientable_counts = true;
    for (std::uint32_t v = 0; v < id_bound; ++v) {
      if (!is_root[v]) continue;
      const int twice_genus = 2 - chi[v];
      if (twice_genus < 0 || twice_genus % 2 != 0) orientable_counts = false;
      genus += twice_genus / 2;
    }
    if (orientable_counts) t.genus = genus;
  }

  // 6. Outward orientation: the signed volume sum of det[a b c] / 6 over each component's faces
  // (relative to one of its vertices, in double) must be positive beyond its rounding, bounded by
  // 1e-9 of the sum of the terms' magnitudes (each term is within about 1e-15 of them). A
  // zero-volume closed mesh (two coincident faces back to back) is not outward.
  if (t.closed && t.consistently_oriented && weld) {
    std::vector<double> volume(id_bound, 0.0), magnitude(id_bound, 0.0);
    std::vector<glm::dvec3> origin(id_bound, glm::dvec3(0.0));
    std::vector<std::uint8_t> has_origin(id_bound, 0);
    for (std::size_t f = 0; f < triangle_count; ++f) {
      const std::uint32_t i0 = indices[f * 3], i1 = indices[f * 3 + 1], i2 = indices[f * 3 + 2];
      if (i0 >= positions.size() || i1 >= positions.size() || i2 >= positions.size()) continue;
      const std::uint32_t w0 = welded[i0], w1 = welded[i1], w2 = welded[i2];
      if (w0 == w1 || w1 == w2 || w0 == w2) continue;  // skipped above too
      const std::uint32_t r = components.find(w0);
      if (!has_origin[r]) {
        origin[r] = glm::dvec3(positions[i0]);
        has_origin[r] = 1;
      }
      const glm::dvec3 a = glm::dvec3(positions[i0]) - origin[r], b = glm::dvec3(positions[i1]) - origin[r],
                       c = glm::dvec3(positions[i2]) - origin[r];
      const glm::dvec3 bc = glm::cross(b, c);
      volume[r] += glm::dot(a, bc);
      magnitude[r] += std::abs(a.x) * (std::abs(b.y * c.z) + std::abs(b.z * c.y)) +
                      std::abs(a.y) * (std::abs(b.z * c.x) + std::abs(b.x * c.z)) +
                      std::abs(a.z) * (std::abs(b.x * c.y) + std::abs(b.y * c.x));
    }
    t.outward = true;
    for (std::uint32_t v = 0; v < id_bound; ++v) {
      if (is_root[v] && !(volume[v] > 1e-9 * magnitude[v])) t.outward = false;
    }
  }
  return m;
}

}  // namespace cullkit
