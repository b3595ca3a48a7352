// Halfedge topology: platonic solids against the Schläfli derivation, genus, boundaries,
// orientation and non-manifold detection on hand-built cases.
#include <cullkit/scene/halfedge_mesh.hpp>
#include <cullkit/scene/mesh_generators.hpp>

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <set>
#include <vector>

namespace cullkit {
namespace {

Topology topo(const Primitive& p) {
  return HalfedgeMesh::build(p.positions, p.indices).topology();
}

/// Schläfli counts derived independently here: V - E + F = 2, pF = 2E = qV.
PolyhedronCounts schlafli(int p, int q) {
  // E (2/p + 2/q - 1) = 2  =>  E = 2pq / (2p + 2q - pq).
  const int e = 2 * p * q / (2 * p + 2 * q - p * q);
  return {2 * e / q, e, 2 * e / p};
}

/// Number of polygonal faces and edges after merging coplanar adjacent triangles (undoes the fan
/// triangulation of quads and pentagons), computed by brute force over triangle pairs.
std::pair<int, int> polygon_faces_and_edges(const Primitive& p) {
  const std::size_t t = p.triangle_count();
  std::vector<glm::vec3> normal(t);
  for (std::size_t i = 0; i < t; ++i) {
    const glm::vec3 a = p.positions[p.indices[3 * i]], b = p.positions[p.indices[3 * i + 1]],
                    c = p.positions[p.indices[3 * i + 2]];
    normal[i] = glm::normalize(glm::cross(b - a, c - a));
  }
  std::vector<std::size_t> group(t);
  std::iota(group.begin(), group.end(), 0);
  std::function<std::size_t(std::size_t)> find = [&](std::size_t x) {
    return group[x] == x ? x : group[x] = find(group[x]);
  };
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::size_t>> edge_faces;
  for (std::size_t i = 0; i < t; ++i) {
    for (int k = 0; k < 3; ++k) {
      std::uint32_t a = p.indices[3 * i + k], b = p.indices[3 * i + (k + 1) % 3];
      edge_faces[{std::min(a, b), std::max(a, b)}].push_back(i);
    }
  }
  int polygon_edges = 0;
  for (const auto& [edge, faces] : edge_faces) {
    if (faces.size() == 2 && glm::dot(normal[faces[0]], normal[faces[1]]) > 0.9999f) {
      group[find(faces[0])] = find(faces[1]);  // a diagonal inside a polygon
    } else {
      ++polygon_edges;
    }
  }
  std::set<std::size_t> roots;
  for (std::size_t i = 0; i < t; ++i) roots.insert(find(i));
  return {static_cast<int>(roots.size()), polygon_edges};
}

struct SolidCase {
  PlatonicSolid solid;
  int p, q;
};

class PlatonicTest : public ::testing::TestWithParam<SolidCase> {};

TEST_P(PlatonicTest, CountsMatchSchlafliSymbol) {
  const SolidCase c = GetParam();
  const PolyhedronCounts expected = schlafli(c.p, c.q);
  const PolyhedronCounts api = platonic_counts(c.solid);
  EXPECT_EQ(api.vertices, expected.vertices);
  EXPECT_EQ(api.edges, expected.edges);
  EXPECT_EQ(api.faces, expected.faces);

  const Primitive mesh = make_platonic(c.solid);
  const Topology t = topo(mesh);
  // Triangulating a p-gon adds p - 3 diagonals and p - 3 faces; vertices are unchanged.
  EXPECT_EQ(t.vertices, static_cast<std::size_t>(expected.vertices));
  EXPECT_EQ(t.faces, static_cast<std::size_t>(expected.faces * (c.p - 2)));
  EXPECT_EQ(t.edges, static_cast<std::size_t>(expected.edges + expected.faces * (c.p - 3)));
  const auto [faces, edges] = polygon_faces_and_edges(mesh);
  EXPECT_EQ(faces, expected.faces);
  EXPECT_EQ(edges, expected.edges);
  EXPECT_EQ(t.euler_characteristic, 2);
  EXPECT_EQ(t.genus, 0);
  EXPECT_TRUE(t.closed);
  EXPECT_TRUE(t.manifold);
  EXPECT_TRUE(t.consistently_oriented);
  EXPECT_EQ(t.components, 1u);
  for (const glm::vec3& v : mesh.positions) EXPECT_NEAR(glm::length(v), 1.0f, 1e-5f);  // circumradius 1
}

INSTANTIATE_TEST_SUITE_P(AllFive, PlatonicTest,
                         ::testing::Values(SolidCase{PlatonicSolid::tetrahedron, 3, 3},
                                           SolidCase{PlatonicSolid::cube, 4, 3},
                                           SolidCase{PlatonicSolid::octahedron, 3, 4},
                                           SolidCase{PlatonicSolid::dodecahedron, 5, 3},
                                           SolidCase{PlatonicSolid::icosahedron, 3, 5}));

TEST(Halfedge, TorusHasGenusOne) {
  const Topology t = topo(make_torus(2.0f, 0.5f, 24, 12));
  EXPECT_TRUE(t.closed);
  EXPECT_TRUE(t.consistently_oriented);
  EXPECT_EQ(t.vertices, 24u * 12u);
  EXPECT_EQ(t.faces, 2u * 24u * 12u);
  EXPECT_EQ(t.edges, 3u * 24u * 12u);
  EXPECT_EQ(t.euler_characteristic, 0);
  EXPECT_EQ(t.genus, 1);
}

TEST(Halfedge, SphereHasGenusZero) {
  const Topology t = topo(make_uv_sphere(1.0f, 16, 9));
  EXPECT_TRUE(t.closed);
  EXPECT_EQ(t.euler_characteristic, 2);
  EXPECT_EQ(t.genus, 0);
  EXPECT_EQ(t.vertices, 2u + 8u * 16u);
}

TEST(Halfedge, GenusSumsOverComponents) {
  Primitive a = make_torus(2.0f, 0.5f, 8, 6);
  const Primitive b = make_torus(1.0f, 0.25f, 8, 6);
  const Primitive s = make_uv_sphere(1.0f, 8, 4);
  auto append = [&a](const Primitive& p, glm::vec3 offset) {
    const auto base = static_cast<std::uint32_t>(a.positions.size());
    for (const glm::vec3& v : p.positions) a.positions.push_back(v + offset);
    for (std::uint32_t i : p.indices) a.indices.push_back(i + base);
  };
  append(b, {10, 0, 0});
  append(s, {-10, 0, 0});
  const Topology t = topo(a);
  EXPECT_EQ(t.components, 3u);
  EXPECT_TRUE(t.closed);
  EXPECT_EQ(t.genus, 2);
  EXPECT_EQ(t.euler_characteristic, 2);  // 0 + 0 + 2
}

TEST(Halfedge, GridIsOpenWithBoundary) {
  const Topology t = topo(make_grid(3, 2, 1.0f, 1.0f));
  EXPECT_TRUE(t.manifold);
  EXPECT_FALSE(t.closed);
  EXPECT_TRUE(t.consistently_oriented);
  EXPECT_EQ(t.boundary_edges, 2u * (3u + 2u));
  EXPECT_EQ(t.vertices, 12u);
  EXPECT_EQ(t.faces, 12u);
  EXPECT_EQ(t.euler_characteristic, 1);  // a disc
  EXPECT_EQ(t.genus, -1);
}

TEST(Halfedge, WeldsSplitVertices) {
  // A box with each face's vertices duplicated (as glTF exporters do for flat normals).
  const Primitive box = make_box(glm::vec3(1.0f));
  Primitive split;
  for (std::uint32_t i : box.indices) {
    split.indices.push_back(static_cast<std::uint32_t>(split.positions.size()));
    split.positions.push_back(box.positions[i]);
  }
  const Topology welded = topo(split);
  EXPECT_TRUE(welded.closed);
  EXPECT_EQ(welded.vertices, 8u);
  EXPECT_EQ(welded.genus, 0);
  // Without positions the indices are taken as they are: 36 separate triangles.
  const Topology raw = HalfedgeMesh::build({}, split.indices).topology();
  EXPECT_FALSE(raw.closed);
  EXPECT_EQ(raw.components, 12u);
  EXPECT_EQ(raw.boundary_edges, 36u);
}

TEST(Halfedge, FlippedTriangleBreaksOrientation) {
  Primitive ico = make_platonic(PlatonicSolid::icosahedron);
  std::swap(ico.indices[4], ico.indices[5]);
  const Topology t = topo(ico);
  EXPECT_TRUE(t.closed) << "still a closed manifold surface";
  EXPECT_FALSE(t.consistently_oriented);
}

TEST(Halfedge, NonManifoldEdgeDetected) {
  // Three triangles sharing edge (0,1).
  const std::vector<glm::vec3> pts{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  const std::vector<std::uint32_t> idx{0, 1, 2, 1, 0, 3, 0, 1, 4};
  const Topology t = HalfedgeMesh::build(pts, idx).topology();
  EXPECT_EQ(t.non_manifold_edges, 1u);
  EXPECT_FALSE(t.manifold);
  EXPECT_FALSE(t.closed);
  EXPECT_EQ(t.edges, 7u);
  EXPECT_EQ(t.boundary_edges, 6u);
}

TEST(Halfedge, NonManifoldVertexDetected) {
  // Two tetrahedra touching at one vertex: every edge has two faces, but the shared vertex has two
  // separate fans.
  Primitive a = make_platonic(PlatonicSolid::tetrahedron);
  const Primitive b = a;
  // b is a point-reflected through a's vertex 0 (v -> 2 v0 - v), so b's vertex 0 is a's vertex 0.
  const glm::vec3 v0 = a.positions[0];
  const auto base = static_cast<std::uint32_t>(a.positions.size());
  for (const glm::vec3& v : b.positions) a.positions.push_back(2.0f * v0 - v);
  // A point reflection reverses orientation: re-wind b's triangles so it still faces outward.
  for (std::size_t i = 0; i < b.indices.size(); i += 3) {
    a.indices.insert(a.indices.end(),
                     {b.indices[i] + base, b.indices[i + 2] + base, b.indices[i + 1] + base});
  }
  const Topology t = topo(a);
  EXPECT_EQ(t.vertices, 7u);
  EXPECT_EQ(t.non_manifold_edges, 0u);
  EXPECT_EQ(t.boundary_edges, 0u);
  EXPECT_FALSE(t.manifold);
  EXPECT_FALSE(t.closed);
  EXPECT_TRUE(t.consistently_oriented);
}

TEST(Halfedge, TwinsAreMutualAndOpposite) {
  const Primitive p = make_uv_sphere(1.0f, 7, 5);
  const HalfedgeMesh he = HalfedgeMesh::build(p.positions, p.indices);
  ASSERT_EQ(he.halfedge_count(), p.indices.size());
  for (std::uint32_t h = 0; h < he.halfedge_count(); ++h) {
    const std::uint32_t t = he.twin(h);
    ASSERT_NE(t, HalfedgeMesh::invalid);
    EXPECT_EQ(he.twin(t), h);
    EXPECT_EQ(he.origin(t), he.origin(HalfedgeMesh::next(h)));
    EXPECT_EQ(he.origin(HalfedgeMesh::next(t)), he.origin(h));
  }
}

TEST(Halfedge, DegenerateAndOutOfRangeTrianglesAreSkipped) {
  const std::vector<glm::vec3> pts{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 1, 0}};
  // (1, 2, 3) is degenerate after welding (2 and 3 coincide); (0, 1, 99) is out of range.
  const std::vector<std::uint32_t> idx{0, 1, 2, 1, 2, 3, 0, 1, 99};
  const Topology t = HalfedgeMesh::build(pts, idx).topology();
  EXPECT_EQ(t.faces, 1u);
  EXPECT_EQ(t.vertices, 3u);
  EXPECT_EQ(t.boundary_edges, 3u);
  const Topology empty = HalfedgeMesh::build({}, {}).topology();
  EXPECT_EQ(empty.faces, 0u);
  EXPECT_FALSE(empty.closed);
  EXPECT_FALSE(empty.manifold);
}

TEST(Halfedge, OutwardNeedsEveryComponentToEncloseAPositiveVolume) {
  const Primitive sphere = make_uv_sphere(1.0f, 16, 8);
  EXPECT_TRUE(topo(sphere).outward);
  EXPECT_TRUE(topo(make_torus(2.0f, 0.5f, 24, 12)).outward);
  // Inside out: still closed and consistently oriented, not outward.
  Primitive inverted = sphere;
  for (std::size_t i = 0; i < inverted.indices.size(); i += 3)
    std::swap(inverted.indices[i + 1], inverted.indices[i + 2]);
  const Topology ti = topo(inverted);
  EXPECT_TRUE(ti.closed && ti.consistently_oriented);
  EXPECT_FALSE(ti.outward);
  // Two components, the second inside out: each is consistent, the mesh is not outward.
  Primitive two = sphere;
  const auto base = static_cast<std::uint32_t>(two.positions.size());
  for (const glm::vec3& v : sphere.positions) two.positions.push_back(v + glm::vec3(5.0f, 0.0f, 0.0f));
  for (std::uint32_t i : inverted.indices) two.indices.push_back(i + base);
  const Topology t2 = topo(two);
  EXPECT_EQ(t2.components, 2u);
  EXPECT_TRUE(t2.closed && t2.consistently_oriented);
  EXPECT_FALSE(t2.outward);
  // Both outward: outward, far from the origin too (the volume is taken about a vertex).
  Primitive far = sphere;
  for (glm::vec3& v : far.positions) v += glm::vec3(1e5f, -2e5f, 3e4f);
  EXPECT_TRUE(topo(far).outward);
  // Zero volume: a closed pair of coincident triangles back to back.
  Primitive flat;
  flat.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  flat.indices = {0, 1, 2, 0, 2, 1};
  const Topology tf = topo(flat);
  EXPECT_TRUE(tf.closed && tf.consistently_oriented);
  EXPECT_FALSE(tf.outward);
  // Open, or NaN positions: never outward.
  Primitive open = sphere;
  open.indices.resize(open.indices.size() - 3);
  EXPECT_FALSE(topo(open).outward);
  Primitive nan = sphere;
  nan.positions[3].x = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(topo(nan).outward);
}

}  // namespace
}  // namespace cullkit
