// The gltfpack -cc (EXT_meshopt_compression + KHR_mesh_quantization) and draco_transcoder
// (KHR_draco_mesh_compression) copies of every shared scene, made at test time: zero false culls
// against the Embree oracle on the decoded scene, every structure and stage; and for the Draco
// copies, which keep nodes and meshes one to one, the same culling results as the original on the
// same views: the oracle's visible objects and the frustum culler's kept objects agree on all but
// the objects whose visibility quantization can flip (at most 2% of object-views).
#include <cullkit/scene/gltf_loader.hpp>

#include <nlohmann/json.hpp>

#include <fstream>

#include "compressed_scenes.hpp"
#include "test_visibility_common.hpp"

namespace cullkit {
namespace {

/// Per-object agreement of the oracle and of a frustum culler between two scenes with the same
/// objects, over the same views.
struct Agreement {
  std::uint64_t object_views{0};    ///< Objects x views compared.
  std::uint64_t oracle_visible{0};  ///< Visible in the original.
  std::uint64_t oracle_differ{0};   ///< Visible in one scene only.
  std::uint64_t frustum_differ{0};  ///< Kept by the frustum culler in one scene only.
};

Agreement compare_scenes(const Scene& a, const Scene& b, std::size_t views, std::uint64_t seed) {
  CullerConfig config;
  config.stages = CullStage::frustum;
  config.structure = CullStructure::flat;
  const Culler ca = Culler::build(a, config);
  const Culler cb = Culler::build(b, config);
  CullContext xa = ca.make_context();
  CullContext xb = cb.make_context();
  const VisibilityOracle oa(a, ca);
  const VisibilityOracle ob(b, cb);
  RandomViewParams rp;
  rp.count = views;
  rp.seed = seed;
  rp.width = 64;
  rp.height = 48;
  const std::vector<View> vs = random_views(a, rp);
  const std::size_t n = ca.object_count();
  std::vector<std::uint8_t> va(n), vb(n);
  std::vector<CullReason> ra(n), rb(n);
  std::vector<CullReason> clusters_a(ca.cluster_count()), clusters_b(cb.cluster_count());
  VisibilityImage ia, ib;
  Agreement g;
  for (const View& v : vs) {
    if (!oa.render(v, ia) || !ob.render(v, ib)) {
      ADD_FAILURE() << "oracle could not render a view";
      continue;
    }
    oa.visible_sets(ia, va, {});
    ob.visible_sets(ib, vb, {});
    EXPECT_EQ(ca.cull(v, xa, {ra, clusters_a}), CullStatus::ok);
    EXPECT_EQ(cb.cull(v, xb, {rb, clusters_b}), CullStatus::ok);
    for (std::size_t i = 0; i < n; ++i) {
      ++g.object_views;
      g.oracle_visible += va[i];
      g.oracle_differ += va[i] != vb[i];
      g.frustum_differ += (ra[i] == CullReason::visible) != (rb[i] == CullReason::visible);
    }
  }
  return g;
}

TEST(VisibilityCompressed, EverySharedSceneCompressed) {
  CULLKIT_REQUIRE_SHARED_DATA(data);
  std::ifstream in(data / "scenes" / "manifest.json");
  ASSERT_TRUE(in.good());
  const nlohmann::json manifest = nlohmann::json::parse(in);
  // Fewer views and cases than test_visibility_shared.cpp: the decoders are what is under test.
  std::vector<test::SweepCase> cases;
  for (test::SweepCase& c : test::standard_cases(false)) {
    if (c.label == "frustum/flat" || c.label == "frustum/bvh" || c.label == "all/bvh" ||
        c.label == "all/graph-aabb")
      cases.push_back(std::move(c));
  }
  const std::size_t views = 40 / static_cast<std::size_t>(test::sanitizer_divisor());
  std::size_t runs = 0, compared = 0;
  std::uint64_t seed = 700;
  for (const test::CompressedVariant& variant : test::compressed_variants()) {
    if (std::string(variant.name) != "meshopt-cc" && std::string(variant.name) != "draco") continue;
    for (const auto& entry : manifest) {
      const std::string name = entry.at("name").get<std::string>();
      const auto file = data / "scenes" / name / entry.at("main").get<std::string>();
      SCOPED_TRACE(name + " " + variant.name);
      std::string why;
      const auto packed = test::make_compressed(file, variant, "visibility", why);
      if (!packed) {
        std::printf("[compressed] skipped %s: %s\n", variant.name, why.c_str());
        break;
      }
      const Scene decoded = load_gltf(*packed);
      runs += test::run_sweep(name + "/" + variant.name, decoded, cases, views, ++seed);
      if (!variant.keeps_structure) continue;
      const Scene original = load_gltf(file);
      ASSERT_EQ(original.mesh_instances().size(), decoded.mesh_instances().size());
      const Agreement g = compare_scenes(original, decoded, views, seed);
      std::printf(
          "[compressed] %-28s %-10s object-views %7llu visible %6llu oracle differs %4llu frustum differs "
          "%4llu\n",
          name.c_str(), variant.name, static_cast<unsigned long long>(g.object_views),
          static_cast<unsigned long long>(g.oracle_visible), static_cast<unsigned long long>(g.oracle_differ),
          static_cast<unsigned long long>(g.frustum_differ));
      EXPECT_LE(g.oracle_differ, 2 + g.object_views / 50) << "the oracle sees different objects";
      EXPECT_LE(g.frustum_differ, 2 + g.object_views / 50) << "the frustum culler keeps different objects";
      EXPECT_GT(g.oracle_visible, 0u);
      ++compared;
    }
  }
  if (runs == 0) GTEST_SKIP() << "no compression tool found (gltfpack, draco_transcoder)";
  EXPECT_GE(compared, 10u);
}

}  // namespace
}  // namespace cullkit
