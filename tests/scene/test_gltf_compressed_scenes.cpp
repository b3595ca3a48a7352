// Every shared scene rewritten by gltfpack (EXT_meshopt_compression -cc / -c, KHR_mesh_quantization,
// float) and draco_transcoder (KHR_draco_mesh_compression) loads, and the decoded scene has the
// original's triangles and world bounds within the quantization error: the world box agrees to
// diagonal * 2^-(bits-1) per coordinate, and the instanced triangle count lies between the
// original's triangles that no quantization can collapse (every edge longer than twice that
// error) and all of the original's (the tools drop degenerate triangles). Skinned scenes are
// compared only for draco_transcoder: gltfpack re-poses skinned meshes, which cullkit draws
// unskinned (docs/gltf.md).
#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/load_error.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <fstream>

#include "compressed_scenes.hpp"
#include "test_data.hpp"

namespace cullkit {
namespace {

/// World-space triangle figures of a scene, in double precision.
struct TriangleFigures {
  std::uint64_t triangles{0};  ///< Instanced triangles.
  std::uint64_t robust{0};     ///< Triangles with every world edge longer than `min_edge`.
  Aabb bounds;                 ///< Exact world box.
};

/// `min_edge` is absolute, or with `per_instance` a fraction of each mesh instance's world-box
/// diagonal (Draco quantizes each mesh over its own box).
TriangleFigures figures(const Scene& scene, double min_edge, bool per_instance = false) {
  TriangleFigures f;
  f.bounds = compute_stats(scene).bounds;
  for (const NodeId n : scene.mesh_instances()) {
    const glm::dmat4 world(scene.graph.world(n));
    const Aabb& box = scene.graph.own_bounds(n).aabb;
    const double edge = per_instance ? min_edge * glm::length(glm::dvec3(box.max - box.min)) : min_edge;
    for (const Primitive& p : scene.meshes[static_cast<std::size_t>(scene.graph.mesh(n))].primitives) {
      for (std::size_t t = 0; t + 2 < p.indices.size(); t += 3) {
        glm::dvec3 c[3];
        for (int k = 0; k < 3; ++k)
          c[k] = glm::dvec3(world * glm::dvec4(glm::dvec3(p.positions[p.indices[t + k]]), 1.0));
        ++f.triangles;
        if (glm::length(c[1] - c[0]) > edge && glm::length(c[2] - c[1]) > edge &&
            glm::length(c[0] - c[2]) > edge) {
          ++f.robust;
        }
      }
    }
  }
  return f;
}

TEST(GltfCompressedScenes, EverySharedSceneDecodesToTheSameTrianglesAndBounds) {
  CULLKIT_REQUIRE_SHARED_DATA(data);
  std::ifstream in(data / "scenes" / "manifest.json");
  ASSERT_TRUE(in.good());
  const nlohmann::json manifest = nlohmann::json::parse(in);
  std::size_t compared = 0;
  std::vector<std::string> skipped;
  for (const test::CompressedVariant& variant : test::compressed_variants()) {
#if defined(CULLKIT_SANITIZED)
    // Under the sanitizers: the two the issue names (every shared scene each), to fit CI.
    if (std::string(variant.name) != "meshopt-cc" && std::string(variant.name) != "draco") continue;
#endif
    for (const auto& entry : manifest) {
      const std::string name = entry.at("name").get<std::string>();
      const auto file = data / "scenes" / name / entry.at("main").get<std::string>();
      SCOPED_TRACE(name + " " + variant.name);
      std::string why;
      const auto packed = test::make_compressed(file, variant, "scenes", why);
      if (!packed) {
        skipped.push_back(std::string(variant.name) + ": " + why);
        break;  // the tool is missing: every scene would skip the same way
      }
      if (*variant.extension != '\0') {
        EXPECT_TRUE(test::uses_extension(*packed, variant.extension))
            << *packed << " does not use " << variant.extension;
      }
      const Scene original = load_gltf(file);
      Scene decoded;
      try {
        decoded = load_gltf(*packed);
      } catch (const LoadError& e) {
        ADD_FAILURE() << "the " << variant.name << " copy does not load: " << e.what();
        continue;
      }
      const TriangleFigures o0 = figures(original, 0.0);
      ASSERT_FALSE(o0.bounds.empty());
      const double diagonal = glm::length(glm::dvec3(o0.bounds.max - o0.bounds.min));
      const double tol =
          variant.position_bits > 0 ? diagonal * std::ldexp(1.0, 1 - variant.position_bits) : diagonal * 1e-6;
      // gltfpack quantizes merged meshes on one grid (scene-sized); Draco each mesh on its own box.
      const double step = variant.position_bits > 0 ? std::ldexp(1.0, 1 - variant.position_bits) : 1e-6;
      const TriangleFigures o =
          variant.keeps_structure ? figures(original, 2.0 * step, true) : figures(original, 2.0 * tol);
      const TriangleFigures d = figures(decoded, 0.0);
      std::printf("[compressed] %-28s %-10s triangles %8llu (original %8llu, robust %8llu)  %s\n",
                  name.c_str(), variant.name, static_cast<unsigned long long>(d.triangles),
                  static_cast<unsigned long long>(o.triangles), static_cast<unsigned long long>(o.robust),
                  std::filesystem::path(*packed).filename().c_str());
      EXPECT_GT(d.triangles, 0u);
      if (entry.value("skins", 0) > 0 && !variant.keeps_structure) continue;  // gltfpack re-poses skins
      EXPECT_GE(d.triangles, o.robust) << "triangles lost";
      EXPECT_LE(d.triangles, o.triangles) << "triangles gained";
      ASSERT_FALSE(d.bounds.empty());
      for (int axis = 0; axis < 3; ++axis) {
        EXPECT_NEAR(d.bounds.min[axis], o.bounds.min[axis], tol) << "axis " << axis << " min";
        EXPECT_NEAR(d.bounds.max[axis], o.bounds.max[axis], tol) << "axis " << axis << " max";
      }
      ++compared;
    }
  }
  for (const std::string& s : skipped) std::printf("[compressed] skipped %s\n", s.c_str());
  if (compared == 0) GTEST_SKIP() << "no compression tool found (gltfpack, draco_transcoder)";
  EXPECT_GE(compared, 10u);
}

}  // namespace
}  // namespace cullkit
