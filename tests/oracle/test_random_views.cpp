// The seeded random views of the oracle sweeps are realistic: near planes of a first-person size
// (within the documented clamps), eye-height walks looking nearly horizontally, no eye inside or
// against a closed mesh unless reported, deterministic for a seed. Checks read the view matrices
// and ask Embree, not the generator's own bookkeeping.
#include <cullkit/oracle/embree_scene.hpp>
#include <cullkit/oracle/visibility_oracle.hpp>
#include <cullkit/scene/mesh_generators.hpp>
#include <cullkit/scene/open_scene.hpp>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace cullkit {
namespace {

// The near plane's centre and corners, unprojected from the view matrix (NDC z of the near plane).
std::array<glm::vec3, 5> near_points(const View& v) {
  const glm::mat4 inv = glm::inverse(v.view_projection);
  const float z = v.depth == DepthConvention::standard ? -1.0f : 1.0f;
  const float xy[5][2] = {{0, 0}, {-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  std::array<glm::vec3, 5> out{};
  for (int k = 0; k < 5; ++k) {
    const glm::vec4 p = inv * glm::vec4(xy[k][0], xy[k][1], z, 1.0f);
    out[static_cast<std::size_t>(k)] = glm::vec3(p) / p.w;
  }
  return out;
}

// Near distance and unit view direction as the matrix has them.
std::pair<float, glm::vec3> near_and_direction(const View& v) {
  const glm::vec3 c = near_points(v)[0];
  return {glm::length(c - v.eye), glm::normalize(c - v.eye)};
}

// Objects whose mesh is closed, by node (Embree's triangle_ref gives nodes).
std::vector<std::uint8_t> closed_nodes(const Scene& scene) {
  std::vector<std::uint8_t> closed(scene.graph.size(), 0);
  for (const NodeId n : scene.mesh_instances()) {
    closed[n] = scene.meshes[static_cast<std::size_t>(scene.graph.mesh(n))].closed() ? 1 : 0;
  }
  return closed;
}

// World triangles of one mesh instance.
void instance_triangles(const Scene& scene, NodeId node, std::vector<glm::vec3>& pos,
                        std::vector<std::uint32_t>& idx) {
  pos.clear();
  idx.clear();
  const glm::mat4& world = scene.graph.world(node);
  for (const Primitive& p : scene.meshes[static_cast<std::size_t>(scene.graph.mesh(node))].primitives) {
    const auto base = static_cast<std::uint32_t>(pos.size());
    for (const glm::vec3& q : p.positions) pos.push_back(glm::vec3(world * glm::vec4(q, 1.0f)));
    for (const std::uint32_t i : p.indices) idx.push_back(base + i);
  }
}

// Crossings of the ray from `o` along `d` with one object's own Embree scene (alone, so the
// coplanar faces of touching neighbours cannot hide each other).
int crossings(const EmbreeScene& solid, const glm::vec3& o, const glm::vec3& d) {
  Ray r;
  r.origin = o;
  r.direction = d;
  int n = 0;
  for (; n < 100000; ++n) {
    const OracleHit h = solid.intersect(r);
    if (!h.hit()) break;
    r.tmin = std::nextafter(h.t, std::numeric_limits<float>::infinity()) * (1.0f + 1e-6f);
  }
  return n;
}

// True when Embree says a segment from the eye to the near plane's centre or a corner touches a
// closed mesh (the near plane cuts into it), or the eye is inside a closed mesh: odd crossings
// along a majority of three generic rays, each object whose box contains the eye alone.
bool eye_in_closed_mesh(const EmbreeScene& embree, const Scene& scene,
                        const std::vector<std::uint8_t>& closed, const View& v) {
  for (const glm::vec3& p : near_points(v)) {
    Ray r;
    r.origin = v.eye;
    r.direction = p - v.eye;
    r.tmax = 1.0f;
    const OracleHit h = embree.intersect(r);
    if (h.hit() && closed[embree.triangle_ref(h.triangle).node]) return true;
  }
  const glm::vec3 dirs[3] = {
      {0.5773f, 0.6129f, 0.5397f}, {-0.7071f, 0.3183f, 0.6314f}, {0.2719f, -0.8411f, 0.4675f}};
  std::vector<glm::vec3> pos;
  std::vector<std::uint32_t> idx;
  for (const NodeId n : scene.mesh_instances()) {
    const Aabb& b = scene.graph.own_bounds(n).aabb;
    if (!closed[n] || glm::any(glm::lessThan(v.eye, b.min)) || glm::any(glm::greaterThan(v.eye, b.max)))
      continue;
    instance_triangles(scene, n, pos, idx);
    const EmbreeScene solid = EmbreeScene::from_triangles(pos, idx);
    int odd = 0;
    for (const glm::vec3& d : dirs) odd += crossings(solid, v.eye, glm::normalize(d)) % 2;
    if (odd >= 2) return true;
  }
  return false;
}

RandomViewParams params(std::size_t count, std::uint64_t seed) {
  RandomViewParams p;
  p.count = count;
  p.seed = seed;
  p.width = 64;
  p.height = 48;
  return p;
}

TEST(RandomViews, NearPlanesAreFirstPersonSized) {
  // Generated scenes are in metres: 0.1-0.5 m whatever the scene's extent (the old rule gave
  // 1e-3 of the diagonal: 2.9 m in a 10k city, 9 m at 100k).
  for (const char* spec :
       {"gen:city:n=10000,seed=1", "gen:rooms:n=800,seed=5", "gen:scatter:n=2000,seed=7"}) {
    SCOPED_TRACE(spec);
    const Scene scene = open_scene(spec);
    const Aabb bounds = compute_stats(scene).bounds;
    const float diag = glm::length(bounds.size());
    for (const RandomView& r : random_view_records(scene, params(30, 2))) {
      const float n = near_and_direction(r.view).first;
      EXPECT_NEAR(n, r.near_plane, 1e-3f * r.near_plane);
      EXPECT_GE(n, 0.1f * 0.999f);
      EXPECT_LE(n, 0.5f * 1.001f);
      EXPECT_LE(n, 1e-2f * diag * 1.001f);
    }
  }
  // Not in metres: a scene 1000 times smaller is clamped by its extent and object sizes.
  const Aabb tiny{glm::vec3(-0.05f), glm::vec3(0.05f)};
  const float diag = glm::length(tiny.size());
  const float n = random_view_near(tiny, 0.01f);
  EXPECT_GE(n, 1e-5f * diag);
  EXPECT_LE(n, 1e-2f * diag);
  for (const View& v : random_views(tiny, params(8, 1))) {
    EXPECT_NEAR(near_and_direction(v).first, n, 1e-3f * n);
  }
  // Small objects in a large scene cap it at the median object size.
  const Aabb big{glm::vec3(-500.0f), glm::vec3(500.0f)};
  EXPECT_FLOAT_EQ(random_view_near(big, 0.05f), 0.05f);
  EXPECT_FLOAT_EQ(random_view_near(big, 10.0f), 0.2f);
}

TEST(RandomViews, EyeHeightWalksExist) {
  // City: street level is the ground slab's top (y = 0); rooms: the floor (y = 0) or furniture.
  for (const char* spec : {"gen:city:n=1500,seed=3", "gen:rooms:n=800,seed=5"}) {
    SCOPED_TRACE(spec);
    const Scene scene = open_scene(spec);
    const auto records = random_view_records(scene, params(60, 4));
    std::size_t walks = 0, at_street = 0;
    for (const RandomView& r : records) {
      const glm::vec3 dir = near_and_direction(r.view).second;
      const bool level = std::fabs(dir.y) <= std::sin(0.1f) + 1e-4f;
      if (r.kind == RandomViewKind::walk) {
        EXPECT_TRUE(level) << "walk direction " << dir.x << " " << dir.y << " " << dir.z;
        EXPECT_NEAR(r.view.eye.y - r.floor, 1.7f, 1e-4f);
      }
      // Counted from the matrices alone: eye 1.7 m above y = 0, looking nearly horizontally.
      if (level && std::fabs(r.view.eye.y - 1.7f) < 1e-4f) ++at_street;
      walks += r.kind == RandomViewKind::walk;
    }
    EXPECT_EQ(walks, 20u);
    EXPECT_GE(at_street, 10u) << "eye-height views standing on the ground";
  }
}

TEST(RandomViews, NoEyeInsideAClosedMeshUnlessReported) {
  for (const char* spec : {"gen:city:n=1500,seed=3", "gen:rooms:n=800,seed=5", "gen:scatter:n=2000,seed=7"}) {
    SCOPED_TRACE(spec);
    const Scene scene = open_scene(spec);
    const EmbreeScene embree = EmbreeScene::from_scene(scene);
    const auto closed = closed_nodes(scene);
    std::size_t redraws = 0;
    for (const RandomView& r : random_view_records(scene, params(90, 5))) {
      EXPECT_FALSE(r.eye_in_closed_mesh);
      EXPECT_EQ(eye_in_closed_mesh(embree, scene, closed, r.view), r.eye_in_closed_mesh)
          << "eye " << r.view.eye.x << " " << r.view.eye.y << " " << r.view.eye.z;
      redraws += r.redraws;
    }
    if (std::strstr(spec, "city") != nullptr) {
      EXPECT_GT(redraws, 0u) << "downtown eyes land in buildings";
    }
  }
}

TEST(RandomViews, EyeInsideEveryDrawIsReported) {
  // One closed box filling the scene bounds: every eye is inside it, so every view is reported
  // after 1 + max_redraws draws. A torus beside it keeps the test honest about boxes: an eye in
  // its hole is inside its box but outside the solid, and is accepted.
  Scene scene;
  Mesh box;
  box.primitives.push_back(make_box(glm::vec3(10.0f)));
  const std::int32_t m = scene.add_mesh(std::move(box));
  ASSERT_TRUE(scene.meshes[static_cast<std::size_t>(m)].closed());
  scene.graph.add_node(invalid_node, "box", LocalTransform{}, m);
  scene.graph.update_all();
  RandomViewParams p = params(12, 3);
  p.max_redraws = 4;
  const EmbreeScene embree = EmbreeScene::from_scene(scene);
  const auto closed = closed_nodes(scene);
  for (const RandomView& r : random_view_records(scene, p)) {
    EXPECT_TRUE(r.eye_in_closed_mesh);
    EXPECT_EQ(r.redraws, 4u);
    EXPECT_TRUE(eye_in_closed_mesh(embree, scene, closed, r.view));
  }
  Scene ring;
  Mesh torus;
  torus.primitives.push_back(make_torus(5.0f, 1.0f, 48, 24));
  const std::int32_t t = ring.add_mesh(std::move(torus));
  ASSERT_TRUE(ring.meshes[static_cast<std::size_t>(t)].closed());
  ring.graph.add_node(invalid_node, "torus", LocalTransform{}, t);
  ring.graph.update_all();
  const EmbreeScene ring_embree = EmbreeScene::from_scene(ring);
  const auto ring_closed = closed_nodes(ring);
  std::size_t in_box = 0;
  for (const RandomView& r : random_view_records(ring, params(60, 6))) {
    EXPECT_FALSE(r.eye_in_closed_mesh);
    EXPECT_FALSE(eye_in_closed_mesh(ring_embree, ring, ring_closed, r.view));
    in_box += r.redraws == 0;
  }
  EXPECT_GT(in_box, 30u) << "eyes inside the torus's box but outside the solid are kept";
}

TEST(RandomViews, SeededAndDeterministic) {
  const Scene scene = open_scene("gen:city:n=800,seed=2");
  const auto a = random_views(scene, params(24, 9));
  const auto b = random_views(scene, params(24, 9));
  const auto c = random_views(scene, params(24, 10));
  ASSERT_EQ(a.size(), 24u);
  ASSERT_EQ(b.size(), a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(std::memcmp(&a[i].view_projection, &b[i].view_projection, sizeof(glm::mat4)), 0) << i;
    EXPECT_EQ(a[i].eye, b[i].eye) << i;
  }
  EXPECT_NE(std::memcmp(&a[0].view_projection, &c[0].view_projection, sizeof(glm::mat4)), 0);
  // Depth conventions and far planes as documented: odd views reversed-Z, every 4th infinite.
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].depth, i % 2 == 1 ? DepthConvention::reversed : DepthConvention::standard) << i;
  }
  const auto records = random_view_records(scene, params(24, 9));
  for (std::size_t i = 0; i < records.size(); ++i) {
    EXPECT_EQ(std::isinf(records[i].far_plane), i % 4 == 3) << i;
  }
}

}  // namespace
}  // namespace cullkit
