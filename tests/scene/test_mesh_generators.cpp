// Procedural meshes: outward winding (positive signed volume), sizes, counts and argument checks.
#include <cullkit/scene/halfedge_mesh.hpp>
#include <cullkit/scene/mesh_generators.hpp>

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace cullkit {
namespace {

/// Signed volume by the divergence theorem: sum of det(a, b, c) / 6; positive when every triangle
/// is counter-clockwise seen from outside.
double signed_volume(const Primitive& p) {
  double v = 0.0;
  for (std::size_t t = 0; t < p.indices.size(); t += 3) {
    const glm::dvec3 a = p.positions[p.indices[t]], b = p.positions[p.indices[t + 1]],
                     c = p.positions[p.indices[t + 2]];
    v += glm::dot(a, glm::cross(b, c)) / 6.0;
  }
  return v;
}

/// Every triangle's normal points away from the centroid (true for convex, origin-centred meshes).
void expect_faces_outward(const Primitive& p) {
  for (std::size_t t = 0; t < p.indices.size(); t += 3) {
    const glm::vec3 a = p.positions[p.indices[t]], b = p.positions[p.indices[t + 1]],
                    c = p.positions[p.indices[t + 2]];
    EXPECT_GT(glm::dot(glm::cross(b - a, c - a), (a + b + c) / 3.0f), 0.0f) << "triangle " << t / 3;
  }
}

TEST(MeshGenerators, BoxVolumeAndCounts) {
  const Primitive box = make_box({1.0f, 2.0f, 3.0f});
  EXPECT_EQ(box.positions.size(), 24u);
  EXPECT_EQ(box.triangle_count(), 12u);
  // Flat shading: every vertex of a triangle carries that triangle's geometric unit normal.
  ASSERT_EQ(box.normals.size(), box.positions.size());
  for (std::size_t t = 0; t < box.indices.size(); t += 3) {
    const glm::vec3 a = box.positions[box.indices[t]], b = box.positions[box.indices[t + 1]],
                    c = box.positions[box.indices[t + 2]];
    const glm::vec3 n = glm::normalize(glm::cross(b - a, c - a));
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_NEAR(glm::distance(box.normals[box.indices[t + k]], n), 0.0f, 1e-6f) << "triangle " << t / 3;
    }
  }
  EXPECT_NEAR(signed_volume(box), 8.0 * 6.0, 1e-4);
  expect_faces_outward(box);
  const Topology t = HalfedgeMesh::build(box.positions, box.indices).topology();
  EXPECT_TRUE(t.closed && t.consistently_oriented);
}

TEST(MeshGenerators, PlatonicSolidsAreOutwardAndRegular) {
  // Exact volumes for circumradius 1.
  const double s3 = std::sqrt(3.0), s5 = std::sqrt(5.0), phi = std::numbers::phi;
  struct Case {
    PlatonicSolid solid;
    double edge;  // edge length for circumradius 1
    double volume_per_edge3;
  } cases[] = {
      {PlatonicSolid::tetrahedron, 4.0 / std::sqrt(6.0), 1.0 / (6.0 * std::sqrt(2.0))},
      {PlatonicSolid::cube, 2.0 / s3, 1.0},
      {PlatonicSolid::octahedron, std::sqrt(2.0), std::sqrt(2.0) / 3.0},
      {PlatonicSolid::dodecahedron, 4.0 / (s3 * (1.0 + s5)), (15.0 + 7.0 * s5) / 4.0},
      {PlatonicSolid::icosahedron, 1.0 / std::sin(2.0 * std::numbers::pi / 5.0), 5.0 * (3.0 + s5) / 12.0},
  };
  (void)phi;
  for (const Case& c : cases) {
    const Primitive p = make_platonic(c.solid);
    expect_faces_outward(p);
    EXPECT_NEAR(signed_volume(p), c.volume_per_edge3 * c.edge * c.edge * c.edge, 1e-4)
        << static_cast<int>(c.solid);
    // Shortest vertex distance is the edge length.
    double shortest = 1e9;
    for (std::size_t i = 0; i < p.positions.size(); ++i)
      for (std::size_t j = i + 1; j < p.positions.size(); ++j)
        shortest = std::min(shortest, static_cast<double>(glm::length(p.positions[i] - p.positions[j])));
    EXPECT_NEAR(shortest, c.edge, 1e-5);
  }
}

TEST(MeshGenerators, SphereApproachesBallVolume) {
  const Primitive coarse = make_uv_sphere(2.0f, 8, 4), fine = make_uv_sphere(2.0f, 128, 64);
  const double ball = 4.0 / 3.0 * std::numbers::pi * 8.0;
  expect_faces_outward(coarse);
  EXPECT_GT(signed_volume(coarse), 0.0);
  EXPECT_LT(signed_volume(coarse), signed_volume(fine));
  EXPECT_NEAR(signed_volume(fine), ball, ball * 2e-3);
  for (const glm::vec3& v : fine.positions) EXPECT_NEAR(glm::length(v), 2.0f, 1e-5f);
  EXPECT_EQ(coarse.positions.size(), 2u + 3u * 8u);
  EXPECT_EQ(coarse.triangle_count(), 2u * 8u * 3u);
}

TEST(MeshGenerators, TorusVolumeIsPappus) {
  const Primitive t = make_torus(3.0f, 1.0f, 256, 128);
  const double exact = 2.0 * std::numbers::pi * std::numbers::pi * 3.0 * 1.0;
  EXPECT_NEAR(signed_volume(t), exact, exact * 2e-3);
  EXPECT_EQ(t.positions.size(), 256u * 128u);
  for (const glm::vec3& v : t.positions)
    EXPECT_NEAR(v.y * v.y + std::pow(std::hypot(v.x, v.z) - 3.0f, 2.0f), 1.0f, 1e-3f);
}

TEST(MeshGenerators, GridFacesUpAndCoversItsRectangle) {
  const Primitive g = make_grid(4, 2, 8.0f, 2.0f);
  EXPECT_EQ(g.positions.size(), 15u);
  EXPECT_EQ(g.triangle_count(), 16u);
  double area = 0.0;
  for (std::size_t t = 0; t < g.indices.size(); t += 3) {
    const glm::vec3 a = g.positions[g.indices[t]], b = g.positions[g.indices[t + 1]],
                    c = g.positions[g.indices[t + 2]];
    const glm::vec3 n = glm::cross(b - a, c - a);
    EXPECT_GT(n.y, 0.0f);
    area += 0.5 * n.y;
  }
  EXPECT_NEAR(area, 16.0, 1e-4);
  for (const glm::vec3& v : g.positions) {
    EXPECT_LE(std::abs(v.x), 4.0f);
    EXPECT_LE(std::abs(v.z), 1.0f);
  }
}

TEST(MeshGenerators, BadArgumentsThrow) {
  EXPECT_THROW((void)make_uv_sphere(1.0f, 2, 4), std::invalid_argument);
  EXPECT_THROW((void)make_uv_sphere(1.0f, 8, 1), std::invalid_argument);
  EXPECT_THROW((void)make_uv_sphere(-1.0f, 8, 4), std::invalid_argument);
  EXPECT_THROW((void)make_uv_sphere(NAN, 8, 4), std::invalid_argument);
  EXPECT_THROW((void)make_torus(1.0f, 2.0f, 8, 8), std::invalid_argument);
  EXPECT_THROW((void)make_torus(2.0f, 1.0f, 2, 8), std::invalid_argument);
  EXPECT_THROW((void)make_grid(0, 1, 1.0f, 1.0f), std::invalid_argument);
  EXPECT_THROW((void)make_grid(1, 1, INFINITY, 1.0f), std::invalid_argument);
  EXPECT_THROW((void)make_box({1.0f, -1.0f, 1.0f}), std::invalid_argument);
}

}  // namespace
}  // namespace cullkit
