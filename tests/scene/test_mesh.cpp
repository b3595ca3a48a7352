// Mesh helpers: strip/fan conversion (hand-checked cases), normals, counts and topology flags.
#include <cullkit/scene/mesh.hpp>
#include <cullkit/scene/mesh_generators.hpp>

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <vector>

namespace cullkit {
namespace {

using Indices = std::vector<std::uint32_t>;

TEST(StripToList, KeepsWindingOfFirstTriangle) {
  // Strip 0 1 2 3 4: triangles (0 1 2), (1 3 2), (2 3 4) per glTF 2.0.
  const Indices strip{0, 1, 2, 3, 4};
  EXPECT_EQ(strip_to_list(strip), (Indices{0, 1, 2, 1, 3, 2, 2, 3, 4}));
}

TEST(StripToList, AllTrianglesFaceTheSameWay) {
  // A zig-zag strip over a planar row of quads: every triangle's normal must be +z.
  std::vector<glm::vec3> pts;
  Indices strip;
  for (std::uint32_t i = 0; i < 10; ++i) {
    pts.emplace_back(static_cast<float>(i / 2), i % 2 == 0 ? 1.0f : 0.0f, 0.0f);
    strip.push_back(i);
  }
  // Vertices alternate top (y=1) / bottom (y=0) moving in +x: (0,1) (0,0) (1,1) (1,0) ...
  const Indices list = strip_to_list(strip);
  ASSERT_EQ(list.size(), 8u * 3u);
  for (std::size_t t = 0; t < list.size(); t += 3) {
    const glm::vec3 n = glm::cross(pts[list[t + 1]] - pts[list[t]], pts[list[t + 2]] - pts[list[t]]);
    EXPECT_GT(n.z, 0.0f) << "triangle " << t / 3;  // first triangle (0,1),(0,0),(1,1) is counter-clockwise
  }
}

TEST(StripToList, DropsDegenerateTrianglesButKeepsParity) {
  // Two strips joined by repeating 3 and 4: 0 1 2 3 | 3 4 | 4 5 6 7.
  const Indices strip{0, 1, 2, 3, 3, 4, 4, 5, 6, 7};
  // Triangles i = 0..7: (0 1 2) (1 3 2) (2 3 3)x (3 4 3)x (3 4 4)x (4 4 5)x (4 5 6) (5 7 6).
  EXPECT_EQ(strip_to_list(strip), (Indices{0, 1, 2, 1, 3, 2, 4, 5, 6, 5, 7, 6}));
}

TEST(StripToList, ShortInputsGiveNothing) {
  EXPECT_TRUE(strip_to_list(Indices{}).empty());
  EXPECT_TRUE(strip_to_list(Indices{0, 1}).empty());
  EXPECT_EQ(strip_to_list(Indices{5, 6, 7}), (Indices{5, 6, 7}));
}

TEST(FanToList, FansAroundTheFirstVertex) {
  const Indices fan{0, 1, 2, 3, 4};
  EXPECT_EQ(fan_to_list(fan), (Indices{0, 1, 2, 0, 2, 3, 0, 3, 4}));
  EXPECT_TRUE(fan_to_list(Indices{0, 1}).empty());
  EXPECT_EQ(fan_to_list(Indices{0, 1, 1, 2}), (Indices{0, 1, 2}));  // degenerate (0 1 1) dropped
}

TEST(FanToList, PolygonKeepsOrientation) {
  // A counter-clockwise hexagon seen from +z: all fan triangles must face +z.
  std::vector<glm::vec3> pts;
  Indices fan;
  for (std::uint32_t i = 0; i < 6; ++i) {
    const float a = 6.2831853f * static_cast<float>(i) / 6.0f;
    pts.emplace_back(std::cos(a), std::sin(a), 0.0f);
    fan.push_back(i);
  }
  const Indices list = fan_to_list(fan);
  ASSERT_EQ(list.size(), 12u);
  for (std::size_t t = 0; t < list.size(); t += 3) {
    EXPECT_GT(glm::cross(pts[list[t + 1]] - pts[list[t]], pts[list[t + 2]] - pts[list[t]]).z, 0.0f);
  }
}

TEST(VertexNormals, BoxCornersPointOutward) {
  Primitive p = make_box({1.0f, 2.0f, 3.0f});
  compute_vertex_normals(p);
  ASSERT_EQ(p.normals.size(), p.positions.size());
  for (std::size_t i = 0; i < p.positions.size(); ++i) {
    EXPECT_NEAR(glm::length(p.normals[i]), 1.0f, 1e-5f);
    EXPECT_GT(glm::dot(p.normals[i], p.positions[i]), 0.0f);
  }
}

TEST(VertexNormals, IsolatedVertexGetsAFiniteNormal) {
  Primitive p;
  p.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 5, 5}};
  p.indices = {0, 1, 2};
  compute_vertex_normals(p);
  EXPECT_NEAR(p.normals[0].z, 1.0f, 1e-6f);
  EXPECT_TRUE(std::isfinite(p.normals[3].x) && std::isfinite(p.normals[3].y) &&
              std::isfinite(p.normals[3].z));
}

TEST(MeshCounts, SumOverPrimitives) {
  Mesh m;
  EXPECT_FALSE(m.closed()) << "a mesh without primitives is not closed";
  m.primitives.push_back(make_box(glm::vec3(1.0f)));
  m.primitives.push_back(make_grid(2, 3, 1.0f, 1.0f));
  EXPECT_EQ(m.triangle_count(), 12u + 12u);
  EXPECT_EQ(m.vertex_count(), 24u + 12u);  // the box has 4 vertices per face (flat normals)
  for (Primitive& p : m.primitives) update_topology(p);
  EXPECT_TRUE(m.primitives[0].closed);
  EXPECT_FALSE(m.primitives[1].closed);
  EXPECT_FALSE(m.closed());
  m.primitives.pop_back();
  EXPECT_TRUE(m.closed());
}

TEST(UpdateTopology, BackfaceSafeNeedsClosedOrientedSingleSided) {
  Primitive box = make_box(glm::vec3(1.0f));
  update_topology(box);
  EXPECT_TRUE(box.closed);
  EXPECT_TRUE(box.backface_safe);

  box.double_sided = true;
  update_topology(box);
  EXPECT_TRUE(box.closed);
  EXPECT_FALSE(box.backface_safe) << "double-sided materials are never backface culled";

  Primitive flipped = make_box(glm::vec3(1.0f));
  std::swap(flipped.indices[1], flipped.indices[2]);  // one triangle wound the other way
  update_topology(flipped);
  EXPECT_TRUE(flipped.closed);
  EXPECT_FALSE(flipped.backface_safe);

  Primitive open = make_grid(4, 4, 1.0f, 1.0f);
  update_topology(open);
  EXPECT_FALSE(open.closed);
  EXPECT_FALSE(open.backface_safe);
}

}  // namespace
}  // namespace cullkit
