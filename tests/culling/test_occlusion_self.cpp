// The occlusion stage's use of closed meshes. Self-occlusion (OcclusionConfig::self_occlusion): the
// clusters of a closed, oriented primitive that it culls are hidden by the same primitive's front
// faces, checked per triangle against exact ray casts in double; it stays off where the argument
// fails (the eye inside, the near plane cutting the object, open, flipped or inside-out meshes).
// Inner polytopes (OcclusionConfig::inner_boxes): a dense sphere hides boxes behind it by its inner
// polytope alone, also one outside its inscribed cube's projection, and nothing from inside.
#include <cullkit/culling/culler.hpp>
#include <cullkit/raster/camera.hpp>
#include <cullkit/scene/inner_box.hpp>
#include <cullkit/scene/mesh.hpp>
#include <cullkit/scene/mesh_generators.hpp>

#include <gtest/gtest.h>

#include "look_view.hpp"
#include "ray_triangle_double.hpp"
#include "test_scenes.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace cullkit {
namespace {

// A double-sided sphere (so the backface stage would never touch it) of 48 x 24 quads: clustered.
Primitive double_sided_sphere() {
  Primitive p = make_uv_sphere(1.0f, 48, 24);
  p.double_sided = true;
  update_topology(p);
  return p;
}

Scene sphere_scene(Primitive p, const LocalTransform& t = {}) {
  return test::one_mesh_scene(std::move(p), t);
}

// The culler with only self-occlusion able to cull: no occluder is ever drawn, and no footprint
// or triangle test runs (those also drop clusters whose own triangles lie off screen).
Culler self_only_culler(const Scene& scene, bool self_occlusion = true) {
  CullerConfig cfg;
  cfg.stages = CullStage::frustum | CullStage::occlusion;
  cfg.occlusion.visible_become_occluders = false;
  cfg.occlusion.max_occluders = 0;
  cfg.occlusion.futile_frames = 0;
  cfg.occlusion.self_occlusion = self_occlusion;
  cfg.occlusion.inner_boxes = false;
  cfg.occlusion.footprint_tests = false;
  cfg.occlusion.triangle_tests = false;
  return Culler::build(scene, cfg);
}

struct Frame {
  std::vector<CullReason> objects, clusters;
  std::size_t culled{0};  // clusters culled for occlusion
};

Frame cull(const Culler& c, const View& view) {
  CullContext ctx = c.make_context();
  Frame f{std::vector<CullReason>(c.object_count()), std::vector<CullReason>(c.cluster_count()), 0};
  EXPECT_EQ(c.cull(view, ctx, {f.objects, f.clusters}), CullStatus::ok);
  for (CullReason r : f.clusters) f.culled += r == CullReason::occlusion ? 1u : 0u;
  return f;
}

// Every triangle of every cluster culled for occlusion faces away from `eye` (world winding,
// flipped by a mirroring matrix) and is hidden: the ray from the eye to points inside it meets a
// front-facing triangle of the same mesh strictly nearer. Returns the triangles checked.
std::size_t expect_culled_triangles_hidden(const Culler& c, const Frame& f, const Primitive& p,
                                           const glm::mat4& world, const glm::dvec3& eye) {
  const bool mirror = glm::determinant(glm::dmat3(world)) < 0.0;
  std::vector<glm::dvec3> w(p.positions.size());
  for (std::size_t i = 0; i < w.size(); ++i)
    w[i] = glm::dvec3(glm::dmat4(world) * glm::dvec4(p.positions[i], 1.0));
  const auto corner = [&](std::size_t t, int i) { return w[p.indices[3 * t + static_cast<std::size_t>(i)]]; };
  const auto outward = [&](std::size_t t) {
    const glm::dvec3 n = glm::cross(corner(t, 1) - corner(t, 0), corner(t, 2) - corner(t, 0));
    return mirror ? -n : n;
  };
  std::size_t checked = 0;
  for (std::size_t t = 0; t < p.triangle_count(); ++t) {
    const std::uint32_t k = c.cluster_of_triangle(0, 0, static_cast<std::uint32_t>(t));
    if (f.clusters[k] != CullReason::occlusion) continue;
    ++checked;
    EXPECT_GT(glm::dot(outward(t), corner(t, 0) - eye), 0.0) << "culled triangle " << t << " faces the eye";
    for (const glm::dvec3 bary :
         {glm::dvec3(1, 1, 1) / 3.0, glm::dvec3(0.8, 0.1, 0.1), glm::dvec3(0.1, 0.1, 0.8)}) {
      const glm::dvec3 target = bary.x * corner(t, 0) + bary.y * corner(t, 1) + bary.z * corner(t, 2);
      const glm::dvec3 d = target - eye;
      bool hidden = false;
      for (std::size_t s = 0; s < p.triangle_count() && !hidden; ++s) {
        if (s == t || !(glm::dot(outward(s), corner(s, 0) - eye) < 0.0)) continue;
        hidden = test::ray_triangle(eye, d, corner(s, 0), corner(s, 1), corner(s, 2)) < 1.0 - 1e-9;
      }
      EXPECT_TRUE(hidden) << "culled triangle " << t << " is seen from the eye";
    }
  }
  return checked;
}

TEST(OcclusionSelf, CulledClustersAreHiddenByTheirOwnFrontFaces) {
  const Primitive p = double_sided_sphere();
  ASSERT_TRUE(p.solid);
  ASSERT_FALSE(p.backface_safe);
  const Scene scene = sphere_scene(p);
  const Culler c = self_only_culler(scene);
  ASSERT_GT(c.cluster_count(), 8u);
  for (const glm::vec3 eye : {glm::vec3(0, 0, 5), glm::vec3(3, -2, 1.5f), glm::vec3(0.4f, 2.5f, 0.2f)}) {
    SCOPED_TRACE(eye.x + 10 * eye.y + 100 * eye.z);
    const Frame f = cull(c, look_view(eye, -glm::normalize(eye), 320, 240, 100.0f));
    EXPECT_EQ(f.objects[0], CullReason::visible);
    // From outside, about half the sphere faces away; the cones' spread keeps some of it.
    EXPECT_GT(f.culled, c.cluster_count() / 4) << "of " << c.cluster_count();
    EXPECT_LT(f.culled, c.cluster_count() * 3 / 4);
    EXPECT_GT(expect_culled_triangles_hidden(c, f, p, glm::mat4(1.0f), glm::dvec3(eye)), 0u);
  }
}

TEST(OcclusionSelf, MirroredAndScaledInstances) {
  const Primitive p = double_sided_sphere();
  LocalTransform t;
  t.translation = glm::vec3(0.5f, -0.25f, 0.0f);
  t.scale = glm::vec3(-1.5f, 0.75f, 1.0f);  // mirrors: the world winding flips
  const Scene scene = sphere_scene(p, t);
  const Culler c = self_only_culler(scene);
  const glm::vec3 eye(1.0f, 2.0f, 4.0f);
  const Frame f =
      cull(c, look_view(eye, glm::normalize(glm::vec3(0.5f, -0.25f, 0.0f) - eye), 320, 240, 100.0f));
  EXPECT_GT(f.culled, c.cluster_count() / 4);
  EXPECT_GT(expect_culled_triangles_hidden(c, f, p, scene.graph.world(0), glm::dvec3(eye)), 0u);
}

TEST(OcclusionSelf, OrthographicViews) {
  const Primitive p = double_sided_sphere();
  const Scene scene = sphere_scene(p);
  const Culler c = self_only_culler(scene);
  const glm::vec3 eye(0.0f, 1.0f, 6.0f);
  const glm::vec3 dir = glm::normalize(-eye);
  const View view = make_view(look_at_matrix(eye, glm::vec3(0.0f), glm::vec3(0, 1, 0)),
                              orthographic_matrix(-2, 2, -1.5f, 1.5f, 0.5f, 50.0f), 320, 240);
  const Frame f = cull(c, view);
  EXPECT_GE(f.culled, c.cluster_count() / 5);  // an exact hemisphere faces away
  // Parallel rays: hidden along -dir from far away (an eye 1e3 back stands in for infinity).
  std::size_t checked = 0;
  for (std::size_t t = 0; t < p.triangle_count(); ++t) {
    const std::uint32_t k = c.cluster_of_triangle(0, 0, static_cast<std::uint32_t>(t));
    if (f.clusters[k] != CullReason::occlusion) continue;
    ++checked;
    const glm::vec3 a = p.positions[p.indices[3 * t]], b = p.positions[p.indices[3 * t + 1]],
                    cc = p.positions[p.indices[3 * t + 2]];
    EXPECT_GT(glm::dot(glm::cross(b - a, cc - a), dir), 0.0f) << "culled triangle " << t << " faces the view";
  }
  EXPECT_GT(checked, 0u);
}

TEST(OcclusionSelf, OffWhereTheArgumentFails) {
  const Primitive closed = double_sided_sphere();
  const Scene scene = sphere_scene(closed);
  {
    // The eye inside the solid: its back faces are what it sees.
    const Culler c = self_only_culler(scene);
    EXPECT_EQ(cull(c, look_view(glm::vec3(0.1f, 0.0f, 0.2f), glm::vec3(0, 0, -1), 320, 240, 100.0f)).culled,
              0u);
    // Outside, but the near plane (0.1) cuts the sphere: the cut opens the solid.
    EXPECT_EQ(cull(c, look_view(glm::vec3(0.0f, 0.0f, 1.05f), glm::vec3(0, 0, -1), 320, 240, 100.0f)).culled,
              0u);
    // Just outside the near plane's reach: allowed again.
    EXPECT_GT(cull(c, look_view(glm::vec3(0.0f, 0.0f, 1.2f), glm::vec3(0, 0, -1), 320, 240, 100.0f)).culled,
              0u);
  }
  const View outside = look_view(glm::vec3(0, 0, 5), glm::vec3(0, 0, -1), 320, 240, 100.0f);
  EXPECT_EQ(cull(self_only_culler(scene, false), outside).culled, 0u) << "self_occlusion off";
  {
    // An open mesh (one triangle removed) is not solid.
    Primitive open = closed;
    open.indices.resize(open.indices.size() - 3);
    update_topology(open);
    ASSERT_FALSE(open.solid);
    EXPECT_EQ(cull(self_only_culler(sphere_scene(open)), outside).culled, 0u);
  }
  {
    // Inside out (every triangle flipped): closed and oriented, but its "back" faces are the near
    // side, seen by a double-sided renderer.
    Primitive inverted = closed;
    for (std::size_t i = 0; i < inverted.indices.size(); i += 3) {
      std::swap(inverted.indices[i + 1], inverted.indices[i + 2]);
    }
    update_topology(inverted);
    ASSERT_FALSE(inverted.solid);
    EXPECT_EQ(cull(self_only_culler(sphere_scene(inverted)), outside).culled, 0u);
  }
  {
    // An inconsistently oriented one (one triangle flipped) neither.
    Primitive flipped = closed;
    std::swap(flipped.indices[1], flipped.indices[2]);
    update_topology(flipped);
    ASSERT_FALSE(flipped.solid);
    EXPECT_EQ(cull(self_only_culler(sphere_scene(flipped)), outside).culled, 0u);
  }
}

TEST(OcclusionInnerBox, ADenseSphereHidesWhatIsBehindItsInnerBox) {
  // 16k sub-pixel triangles: without union coverage only the inner box can occlude.
  Primitive sphere = make_uv_sphere(1.0f, 128, 64);
  sphere.double_sided = true;
  update_topology(sphere);
  const glm::vec3 behind[] = {{0.0f, 0.0f, -2.5f}, {0.2f, 0.15f, -2.0f}, {-0.2f, 0.1f, -3.0f}};
  const Scene scene = test::mesh_and_boxes(std::move(sphere), 0.05f, behind);
  for (const bool inner_boxes : {false, true}) {
    CullerConfig cfg;
    cfg.stages = CullStage::frustum | CullStage::occlusion;
    cfg.occlusion.union_coverage = false;
    cfg.occlusion.inner_boxes = inner_boxes;
    const Culler c = Culler::build(scene, cfg);
    CullContext ctx = c.make_context();
    std::vector<CullReason> out(c.object_count());
    const View outside = look_view(glm::vec3(0, 0, 6), glm::vec3(0, 0, -1), 640, 360, 100.0f);
    ASSERT_EQ(c.cull(outside, ctx, {out, {}}), CullStatus::ok);
    EXPECT_EQ(out[0], CullReason::visible);
    for (std::size_t o = 1; o < out.size(); ++o) {
      EXPECT_EQ(out[o], inner_boxes ? CullReason::occlusion : CullReason::visible) << "box " << o;
    }
    // From inside the sphere nothing is hidden (its box reaches in front of the near plane).
    ASSERT_EQ(c.cull(look_view(glm::vec3(0, 0, 0.5f), glm::vec3(0, 0, -1), 640, 360, 100.0f), ctx, {out, {}}),
              CullStatus::ok);
    for (std::size_t o = 1; o < out.size(); ++o)
      EXPECT_EQ(out[o], CullReason::visible) << "inside, box " << o;
  }
}

TEST(OcclusionInnerBox, TheCutBoxHidesWhatTheInscribedCubeCannot) {
  // Seen along -z from 6 units, the sphere's cut box projects to the square of its middle section
  // (half side about 0.68 at depth about 5.76: 0.118 in tan units), its inscribed cube to that of
  // its near face (0.577 at 5.42: 0.1065). A box at tan 0.112 lies between the two.
  Primitive sphere = make_uv_sphere(1.0f, 128, 64);
  sphere.double_sided = true;
  update_topology(sphere);
  const std::optional<Aabb> cube = inner_box(sphere.positions, sphere.indices);
  ASSERT_TRUE(cube.has_value());
  double cube_tan = 0.0;
  for (int i = 0; i < 8; ++i) {
    const glm::dvec3 v((i & 1) ? cube->max.x : cube->min.x, 0.0, (i & 4) ? cube->max.z : cube->min.z);
    cube_tan = std::max(cube_tan, v.x / (6.0 - v.z));
  }
  const float half = 0.015f;
  const glm::vec3 behind[] = {{0.112f * 8.5f, 0.0f, -2.5f}};
  const double box_tan = (behind[0].x - half) / (6.0 - (behind[0].z + half));
  ASSERT_GT(box_tan, cube_tan + 0.002) << "outside the cube's projection by more than a pixel";
  const Scene scene = test::mesh_and_boxes(std::move(sphere), half, behind);
  CullerConfig cfg;
  cfg.stages = CullStage::frustum | CullStage::occlusion;
  cfg.occlusion.union_coverage = false;
  cfg.occlusion.width = 1536;
  cfg.occlusion.height = 768;
  const Culler c = Culler::build(scene, cfg);
  CullContext ctx = c.make_context();
  std::vector<CullReason> out(c.object_count());
  ASSERT_EQ(c.cull(look_view(glm::vec3(0, 0, 6), glm::vec3(0, 0, -1), 1280, 720, 100.0f), ctx, {out, {}}),
            CullStatus::ok);
  EXPECT_EQ(out[0], CullReason::visible);
  EXPECT_EQ(out[1], CullReason::occlusion);
}

}  // namespace
}  // namespace cullkit
