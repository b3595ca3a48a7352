// glTF animation end to end: a skinned bar with a two-joint skeleton (LINEAR rotation, STEP
// translation, CUBICSPLINE scale) and a morphed triangle whose CUBICSPLINE weights overshoot their
// keyframes. Every frame the skinned and morphed vertices, recomputed here in double from the
// file's own arrays, lie inside the bounds the library reports; play() marks only animated
// nodes; bad animation data is refused naming its JSON path. On the shared RecursiveSkeletons
// scene (84 skins over four skeletons), 30 frames over the whole animation.
#include <cullkit/scene/animation.hpp>
#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/load_error.hpp>

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <test_data.hpp>
#include "gltf_test_builder.hpp"

namespace cullkit {
namespace {

using nlohmann::json;

constexpr int kFloat = 5126, kUByte = 5121, kUShort = 5123;

// Bar vertices: 5 levels y = 0, 0.5, .., 2 of a 0.2 x 0.2 square.
std::vector<float> bar_positions() {
  std::vector<float> p;
  for (int level = 0; level < 5; ++level) {
    for (int k = 0; k < 4; ++k) {
      p.push_back(k % 2 == 0 ? -0.1f : 0.1f);
      p.push_back(0.5f * static_cast<float>(level));
      p.push_back(k < 2 ? -0.1f : 0.1f);
    }
  }
  return p;
}

// Unnormalised on purpose (sums of 2): the loader normalises; the reference below does too.
std::vector<float> bar_weights() {
  std::vector<float> w;
  for (int v = 0; v < 20; ++v) {
    const float y = 0.5f * static_cast<float>(v / 4);
    w.insert(w.end(), {2.0f * (1.0f - y / 2.0f), y, 0.0f, 0.0f});
  }
  return w;
}

// The test document; `edit` may break it before it is serialised.
std::string document(const std::function<void(test::GltfBuilder&)>& edit = {}) {
  test::GltfBuilder b;
  const int pos = b.add_positions(bar_positions());
  std::vector<std::uint16_t> idx;
  for (int level = 0; level < 4; ++level) {
    const auto o = static_cast<std::uint16_t>(4 * level);
    idx.insert(idx.end(), {o, static_cast<std::uint16_t>(o + 1), static_cast<std::uint16_t>(o + 5), o,
                           static_cast<std::uint16_t>(o + 5), static_cast<std::uint16_t>(o + 4)});
  }
  const int ind = b.add_accessor(idx, kUShort, "SCALAR", idx.size());
  std::vector<std::uint8_t> joints;
  for (int v = 0; v < 20; ++v) joints.insert(joints.end(), {0, 1, 0, 0});
  const int jnt = b.add_accessor(joints, kUByte, "VEC4", 20);
  const int wgt = b.add_accessor(bar_weights(), kFloat, "VEC4", 20);
  b.doc["meshes"].push_back(
      {{"primitives",
        {{{"attributes", {{"POSITION", pos}, {"JOINTS_0", jnt}, {"WEIGHTS_0", wgt}}}, {"indices", ind}}}}});
  // Inverse bind matrices: joint 0 at the origin, joint 1 at (0, 1, 0).
  std::vector<float> ibm(32, 0.0f);
  for (int m = 0; m < 2; ++m) {
    for (int d = 0; d < 4; ++d) ibm[static_cast<std::size_t>(16 * m + 5 * d)] = 1.0f;
  }
  ibm[16 + 13] = -1.0f;
  const int ibm_acc = b.add_accessor(ibm, kFloat, "MAT4", 2);
  // Morphed triangle: two targets.
  const int tri = b.add_positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
  const int t0 = b.add_positions({0, 0, 1, 0, 0, 1, 0, 0, 1});
  const int t1 = b.add_positions({1, 0, 0, 0, 0, 0, 0, -1, 0});
  b.doc["meshes"].push_back(
      {{"primitives",
        {{{"attributes", {{"POSITION", tri}}}, {"targets", {{{"POSITION", t0}}, {{"POSITION", t1}}}}}}},
       {"weights", {0.5, 0.0}}});
  const int j0 = b.add_node({{"name", "j0"}, {"children", {1}}});
  b.add_node({{"name", "j1"}, {"translation", {0, 1, 0}}});
  const int skinned = b.add_node({{"name", "bar"}, {"mesh", 0}, {"skin", 0}, {"translation", {100, 0, 0}}});
  const int morphed = b.add_node({{"name", "tri"}, {"mesh", 1}, {"translation", {5, 0, 0}}});
  const int still = b.add_node({{"name", "still"}, {"children", {5, 6, 7}}});
  for (int k = 0; k < 3; ++k) b.add_node({{"name", "leaf"}});
  b.doc["skins"] = json::array({{{"joints", {0, 1}}, {"inverseBindMatrices", ibm_acc}}});
  const float h = std::sqrt(0.5f);
  const int in01 = b.add_accessor(std::vector<float>{0, 1}, kFloat, "SCALAR", 2);
  const int in_step = b.add_accessor(std::vector<float>{0, 0.5f}, kFloat, "SCALAR", 2);
  const int rot = b.add_accessor(std::vector<float>{0, 0, 0, 1, 0, 0, h, h}, kFloat, "VEC4", 2);
  const int tr = b.add_accessor(std::vector<float>{0, 0, 0, 1, 0, 0}, kFloat, "VEC3", 2);
  const int sc = b.add_accessor(std::vector<float>{0, 0, 0, 1, 1, 1, 1, 1, 1, 0, 0, 0, 2, 2, 2, 0, 0, 0},
                                kFloat, "VEC3", 6);
  // Weights: per keyframe in-tangents, values, out-tangents of both targets.
  const int wt =
      b.add_accessor(std::vector<float>{0, 0, 0, 0, 8, -8, -8, 8, 1, 1, 0, 0}, kFloat, "SCALAR", 12);
  b.doc["animations"] =
      json::array({{{"name", "move"},
                    {"samplers",
                     {{{"input", in01}, {"output", rot}},
                      {{"input", in_step}, {"output", tr}, {"interpolation", "STEP"}},
                      {{"input", in01}, {"output", sc}, {"interpolation", "CUBICSPLINE"}},
                      {{"input", in01}, {"output", wt}, {"interpolation", "CUBICSPLINE"}}}},
                    {"channels",
                     {{{"sampler", 0}, {"target", {{"node", 1}, {"path", "rotation"}}}},
                      {{"sampler", 1}, {"target", {{"node", 0}, {"path", "translation"}}}},
                      {{"sampler", 2}, {"target", {{"node", 1}, {"path", "scale"}}}},
                      {{"sampler", 3}, {"target", {{"node", morphed}, {"path", "weights"}}}}}}}});
  b.set_scene({j0, skinned, morphed, still});
  if (edit) edit(b);
  return b.gltf();
}

Scene load(const std::string& text) {
  return load_gltf_from_memory(text.data(), text.size(), ".", "anim.gltf");
}

// Skinned positions in double straight from the definition (weights normalised here).
std::vector<glm::dvec3> reference_skinning(const Scene& s, const DeformedMesh& d, std::size_t prim) {
  const Skin& skin = s.animation.skins[static_cast<std::size_t>(d.skin)];
  const DeformedPrimitive& p = d.primitives[prim];
  std::vector<glm::dvec3> out;
  for (std::size_t v = 0; v < p.base.size(); ++v) {
    glm::dvec3 m(p.base[v]);
    for (std::uint32_t k = 0; k < d.targets; ++k) {
      m += static_cast<double>(d.weights[k]) * glm::dvec3(p.deltas[k * p.base.size() + v]);
    }
    glm::dvec3 acc(0.0);
    double total = 0.0;
    for (std::uint32_t i = 0; i < p.influences; ++i) {
      const double w = p.weights[v * p.influences + i];
      const std::uint32_t j = p.joints[v * p.influences + i];
      const glm::dmat4 jm = glm::dmat4(s.graph.world(skin.joints[j])) * glm::dmat4(skin.inverse_bind[j]);
      acc += w * glm::dvec3(jm * glm::dvec4(m, 1.0));
      total += w;
    }
    out.push_back(acc / total);
  }
  return out;
}

NodeId named(const Scene& s, const std::string& name) {
  for (NodeId n = 0; n < s.graph.size(); ++n) {
    if (s.graph.name(n) == name) return n;
  }
  return invalid_node;
}

bool inside(const Aabb& box, const glm::dvec3& p) {
  for (int c = 0; c < 3; ++c) {
    if (p[c] < static_cast<double>(box.min[c]) || p[c] > static_cast<double>(box.max[c])) return false;
  }
  return true;
}

TEST(GltfAnimation, ReadsSkinsMorphsAndChannels) {
  const Scene s = load(document());
  ASSERT_EQ(s.animation.animations.size(), 1u);
  EXPECT_EQ(s.animation.animations[0].channels.size(), 4u);
  EXPECT_FLOAT_EQ(s.animation.end_time(), 1.0f);
  ASSERT_EQ(s.animation.skins.size(), 1u);
  ASSERT_EQ(s.animation.deformed.size(), 2u);
  const DeformedMesh& bar = s.animation.deformed[0];
  EXPECT_EQ(bar.skin, 0);
  // The skinned mesh sits on a root with the identity transform; the glTF node keeps no mesh.
  EXPECT_EQ(s.graph.parent(bar.node), invalid_node);
  EXPECT_EQ(s.graph.mesh(bar.source), no_mesh);
  EXPECT_EQ(s.graph.world(bar.node), glm::mat4(1.0f));
  // Rest pose: the bar is where its joints put it, not at the node's (100, 0, 0).
  const Aabb& box = s.graph.own_bounds(bar.node).aabb;
  EXPECT_NEAR(box.min.y, 0.0f, 1e-5f);
  EXPECT_NEAR(box.max.y, 2.0f, 1e-5f);
  EXPECT_LT(box.max.x, 1.0f);
  // Weights were normalised (the file's sum to 2).
  EXPECT_NEAR(bar.primitives[0].weights[0], 1.0f, 1e-6f);
  // Morph weight range covers the cubic overshoot: target 0 reaches 2.5 at t = 0.5.
  const DeformedMesh& tri = s.animation.deformed[1];
  EXPECT_EQ(tri.targets, 2u);
  EXPECT_LE(tri.weight_min[0], 0.0f);
  EXPECT_GE(tri.weight_max[0], 2.5f);
  EXPECT_LE(tri.weight_min[1], -1.5f);
  EXPECT_FLOAT_EQ(tri.weights[0], 0.5f);  // the mesh's default weights
  bool warned = false;
  for (const std::string& w : s.warnings) warned |= w.find("WEIGHTS_0") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(GltfAnimation, BoundsEncloseDoubleSkinnedAndMorphedVerticesEveryFrame) {
  Scene s = load(document());
  const DeformedMesh& bar = s.animation.deformed[0];
  const DeformedMesh& tri = s.animation.deformed[1];
  double worst = 0.0;
  for (int f = 0; f <= 200; ++f) {
    const double t = -0.1 + 1.2 * f / 200.0;
    ASSERT_EQ(animate(s, t), AnimateStatus::ok);
    ASSERT_FALSE(s.graph.needs_update());
    const Aabb& box = s.graph.own_bounds(bar.node).aabb;
    const std::vector<glm::dvec3> ref = reference_skinning(s, bar, 0);
    const std::vector<glm::vec3>& written =
        s.meshes[static_cast<std::size_t>(bar.mesh)].primitives[0].positions;
    for (std::size_t v = 0; v < ref.size(); ++v) {
      ASSERT_TRUE(inside(box, ref[v])) << "t " << t << " vertex " << v;
      worst = std::max(worst, glm::length(glm::dvec3(written[v]) - ref[v]));
    }
    // The morphed triangle in world space against its node's own bounds.
    const glm::dmat4 w(s.graph.world(tri.node));
    const DeformedPrimitive& p = tri.primitives[0];
    for (std::size_t v = 0; v < 3; ++v) {
      glm::dvec3 m(p.base[v]);
      for (std::uint32_t k = 0; k < 2; ++k) m += double(tri.weights[k]) * glm::dvec3(p.deltas[k * 3 + v]);
      ASSERT_TRUE(inside(s.graph.own_bounds(tri.node).aabb, glm::dvec3(w * glm::dvec4(m, 1.0))))
          << "t " << t << " vertex " << v;
    }
  }
  EXPECT_LT(worst, 1e-5);
  // Hand-checked pose at t = 0.5: joint 1 turned 45 degrees about z, joint 0 moved by the STEP
  // key to x = 1, joint 1's scale the Hermite value 0.5 + 0.125 * 1 + 0.5 * 2 = 1.625.
  ASSERT_EQ(animate(s, 0.5), AnimateStatus::ok);
  const glm::vec3 tip = glm::vec3(s.graph.world(named(s, "j1")) * glm::vec4(0, 1, 0, 1));
  const float c = std::cos(glm::radians(45.0f)) * 1.625f;
  EXPECT_NEAR(tip.x, 1.0f - c, 1e-5f);
  EXPECT_NEAR(tip.y, 1.0f + c, 1e-5f);
  EXPECT_NEAR(s.animation.deformed[1].weights[0], 2.5f, 1e-5f);
  EXPECT_NEAR(s.animation.deformed[1].weights[1], -1.5f, 1e-5f);
}

TEST(GltfAnimation, PlayMarksOnlyAnimatedNodes) {
  Scene s = load(document());
  ASSERT_EQ(animate(s, 0.25), AnimateStatus::ok);
  play(s, 0.3);
  // Joint 1's rotation and scale change; joint 0's STEP translation holds: only joint 1 is dirty,
  // and update() walks joint 1's subtree (itself) only.
  EXPECT_EQ(s.graph.first_dirty_node(), named(s, "j1"));
  s.graph.update();
  EXPECT_EQ(s.graph.last_update_count(), 1u);
  play(s, 0.3);  // same time: nothing changes, nothing is marked
  EXPECT_FALSE(s.graph.needs_update());
}

void expect_refused(const std::function<void(test::GltfBuilder&)>& edit, const std::string& path,
                    const std::string& reason) {
  try {
    (void)load(document(edit));
    ADD_FAILURE() << "loaded; expected " << path << ": " << reason;
  } catch (const LoadError& e) {
    EXPECT_NE(e.json_path().find(path), std::string::npos) << e.what();
    EXPECT_NE(e.reason().find(reason), std::string::npos) << e.what();
  }
}

// Replaces accessor `a`'s data view with new floats of the same length.
void overwrite_floats(test::GltfBuilder& b, int a, const std::vector<float>& values) {
  const int view = b.add_view(values.data(), values.size() * sizeof(float));
  b.doc["accessors"][static_cast<std::size_t>(a)]["bufferView"] = view;
}

int sampler_input(test::GltfBuilder& b, int s) {
  return b.doc["animations"][0]["samplers"][static_cast<std::size_t>(s)]["input"].get<int>();
}

TEST(GltfAnimation, BadDataIsRefusedNamingItsPath) {
  expect_refused(
      [](test::GltfBuilder& b) {
        overwrite_floats(b, sampler_input(b, 0), {0, std::nanf("")});
      },
      "animations[0].samplers[0].input", "NaN");
  expect_refused(
      [](test::GltfBuilder& b) {
        overwrite_floats(b, sampler_input(b, 1), {0.5f, 0.5f});
      },
      "animations[0].samplers[1].input", "strictly increasing");
  expect_refused(
      [](test::GltfBuilder& b) {
        overwrite_floats(b, sampler_input(b, 1), {-1.0f, 0.5f});
      },
      "animations[0].samplers[1].input", "negative");
  expect_refused(
      [](test::GltfBuilder& b) {
        const int out = b.doc["animations"][0]["samplers"][0]["output"].get<int>();
        overwrite_floats(b, out, {0, 0, 0, 1, 0, std::numeric_limits<float>::infinity(), 0, 1});
      },
      "animations[0].samplers[0].output", "NaN or infinite");
  expect_refused(  // CUBICSPLINE needs 3 elements per keyframe
      [](test::GltfBuilder& b) { b.doc["animations"][0]["samplers"][0]["interpolation"] = "CUBICSPLINE"; },
      "animations[0].samplers[0].output", "expected 6");
  expect_refused(
      [](test::GltfBuilder& b) {
        b.doc["animations"][0]["channels"][2]["target"]["path"] = "rotation";  // node 1 rotation twice
      },
      "animations[0].channels[2].target", "already animated");
  expect_refused([](test::GltfBuilder& b) { b.doc["animations"][0]["channels"][0]["target"]["node"] = 99; },
                 "animations[0].channels[0].target.node", "");
  expect_refused([](test::GltfBuilder& b) { b.doc["skins"][0]["joints"][1] = 42; }, "skins[0].joints[1]", "");
  expect_refused(
      [](test::GltfBuilder& b) {
        std::vector<std::uint8_t> joints(80, 0);
        joints[5] = 7;  // vertex 1 influence 1 (weight > 0) names joint 7 of 2
        const int a = b.add_accessor(joints, kUByte, "VEC4", 20);
        b.doc["meshes"][0]["primitives"][0]["attributes"]["JOINTS_0"] = a;
      },
      "JOINTS_0", "joint index 7");
  expect_refused(
      [](test::GltfBuilder& b) {
        std::vector<float> w = bar_weights();
        w[4] = -0.5f;
        const int a = b.add_accessor(w, kFloat, "VEC4", 20);
        b.doc["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"] = a;
      },
      "WEIGHTS_0", "negative");
  expect_refused(
      [](test::GltfBuilder& b) {
        const int a = b.add_accessor(std::vector<float>(16, 0.0f), kFloat, "MAT4", 1);
        b.doc["skins"][0]["inverseBindMatrices"] = a;
      },
      "skins[0].inverseBindMatrices", "1 matrices for 2 joints");
}

TEST(GltfAnimation, UnsupportedChannelsAreSkippedWithAWarning) {
  const Scene s = load(document([](test::GltfBuilder& b) {
    b.doc["animations"][0]["channels"][1]["target"]["path"] = "pointer";
    b.doc["animations"][0]["channels"][3]["target"]["node"] = 4;  // "still": no morph targets
  }));
  EXPECT_EQ(s.animation.animations[0].channels.size(), 2u);
  int warnings = 0;
  for (const std::string& w : s.warnings) warnings += w.find("channel skipped") != std::string::npos;
  EXPECT_EQ(warnings, 2);
}

TEST(GltfAnimation, UnknownInterpolationSkipsItsChannelsWithAWarning) {
  // The schema's list of interpolations is open: another value is valid glTF, but cannot be
  // sampled.
  const Scene base = load(document());
  const Scene s = load(document(
      [](test::GltfBuilder& b) { b.doc["animations"][0]["samplers"][0]["interpolation"] = "SMOOTH"; }));
  ASSERT_EQ(s.animation.animations.size(), 1u);
  EXPECT_LT(s.animation.animations[0].channels.size(), base.animation.animations[0].channels.size());
  bool warned = false;
  for (const std::string& w : s.warnings) {
    warned |= w.find("animations[0].samplers[0].interpolation") != std::string::npos &&
              w.find("unknown interpolation") != std::string::npos;
  }
  EXPECT_TRUE(warned);
}

TEST(GltfAnimation, RecursiveSkeletonsBoundsHoldThroughTheAnimation) {
  CULLKIT_REQUIRE_SHARED_DATA(data);
  const auto file = data / "scenes" / "RecursiveSkeletons" / "RecursiveSkeletons.glb";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not found";
  Scene s = load_gltf(file);
  ASSERT_EQ(s.animation.deformed.size(), 84u);
  const double t0 = s.animation.start_time(), t1 = s.animation.end_time();
  ASSERT_GT(t1, t0);
  const int steps = 30;
  double worst = 0.0;
  std::size_t checked = 0;
  for (int f = 0; f < steps; ++f) {
    const double t = t0 + (t1 - t0) * f / (steps - 1);
    ASSERT_EQ(animate(s, t), AnimateStatus::ok);
    for (const DeformedMesh& d : s.animation.deformed) {
      const Aabb& box = s.graph.own_bounds(d.node).aabb;
      for (std::size_t p = 0; p < d.primitives.size(); ++p) {
        const std::vector<glm::dvec3> ref = reference_skinning(s, d, p);
        const auto& written = s.meshes[static_cast<std::size_t>(d.mesh)].primitives[p].positions;
        for (std::size_t v = 0; v < ref.size(); ++v) {
          ASSERT_TRUE(inside(box, ref[v])) << "t " << t << " node " << d.node << " vertex " << v;
          worst = std::max(worst, glm::length(glm::dvec3(written[v]) - ref[v]) / (1.0 + glm::length(ref[v])));
          ++checked;
        }
      }
    }
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_GT(checked, 0u);
}

}  // namespace
}  // namespace cullkit
