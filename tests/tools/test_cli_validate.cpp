// `cullkit validate`: JSON fields, zero false culls on a generated scene, usage errors.
#include <cullkit/raster/camera.hpp>
#include <cullkit/scene/open_scene.hpp>

#include <gtest/gtest.h>
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "cli_util.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <string>

namespace {

using Result = cullkit::test::CliResult;
using cullkit::test::run_cli_stdout;

TEST(CliValidate, JsonFieldsAndNoFalseCulls) {
  const Result r = run_cli_stdout(
      "validate gen:rooms:n=300,seed=2 --views 12 --seed 3 --size 64x48 --cull "
      "frustum,portal,occlusion,backface --structure graph --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.contains("per_view"));
  ASSERT_EQ(j["per_view"].size(), 12u);
  const auto& t = j["total"];
  for (const char* k :
       {"views", "objects", "oracle_visible", "kept", "false_culls", "tightness", "cull_ms_median"}) {
    EXPECT_TRUE(t.contains(k)) << k;
  }
  EXPECT_EQ(t["views"].get<int>(), 12);
  EXPECT_EQ(t["false_culls"].get<int>(), 0);
  EXPECT_GE(t["kept"].get<long long>(), t["oracle_visible"].get<long long>());
  EXPECT_GT(t["tightness"].get<double>(), 0.0);
  for (const auto& v : j["per_view"]) {
    EXPECT_TRUE(v.contains("oracle_visible") && v.contains("kept") && v.contains("false_culls") &&
                v.contains("tightness"));
  }
}

// Per view, the camera (enough to rebuild the view) and the glTF node indices of every
// oracle-visible and every kept object. An ID buffer drawn by another renderer from the camera
// fields must see the oracle's nodes; here the rebuilt view matrix is checked against the
// reported one and the node lists against the culling invariants, and the nodes of a file
// written by `cullkit gen` against the same scene loaded from that file.
TEST(CliValidate, JsonCameraAndNodesPerView) {
  const Result r = run_cli_stdout(
      "validate gen:city:n=300,seed=4 --views 6 --seed 2 --size 80x60 --cull frustum,occlusion --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["node_indices"], "cullkit gen");
  for (const auto& v : j["per_view"]) {
    const auto& c = v["camera"];
    for (const char* k :
         {"eye", "target", "up", "fovy_deg", "near", "far", "size", "depth", "view_projection"}) {
      ASSERT_TRUE(c.contains(k)) << k;
    }
    EXPECT_EQ(c["size"], nlohmann::json::array({80, 60}));
    const auto v3 = [](const nlohmann::json& a) {
      return glm::vec3(a[0].get<float>(), a[1].get<float>(), a[2].get<float>());
    };
    const bool reversed = c["depth"] == "reversed";
    const float far = c["far"].is_null() ? INFINITY : c["far"].get<float>();
    const glm::mat4 vp =
        cullkit::perspective_matrix(
            c["fovy_deg"].get<float>() * 3.14159265f / 180.0f, 80.0f / 60.0f, c["near"].get<float>(), far,
            reversed ? cullkit::DepthConvention::reversed : cullkit::DepthConvention::standard) *
        cullkit::look_at_matrix(v3(c["eye"]), v3(c["target"]), v3(c["up"]));
    for (int k = 0; k < 16; ++k) {
      const float got = c["view_projection"][static_cast<std::size_t>(k)].get<float>();
      EXPECT_NEAR(vp[k / 4][k % 4], got, 1e-3f * std::max(1.0f, std::fabs(got))) << k;
    }
    const auto seen = v["oracle_visible_nodes"].get<std::vector<long long>>();
    const auto kept = v["kept_nodes"].get<std::vector<long long>>();
    EXPECT_EQ(seen.size(), v["oracle_visible"].get<std::size_t>());
    EXPECT_EQ(kept.size(), v["kept"].get<std::size_t>());
    EXPECT_TRUE(std::includes(kept.begin(), kept.end(), seen.begin(), seen.end())) << "no false culls";
  }
}

TEST(CliValidate, NodeIndicesFollowTheGltfFile) {
  const std::string file = std::string(CULLKIT_BINARY_DIR) + "/validate-nodes.glb";
  ASSERT_EQ(run_cli_stdout("gen rooms:n=200,seed=5 --out '" + file + "'").code, 0);
  const Result r =
      run_cli_stdout("validate '" + file + "' --views 4 --size 64x48 --cull frustum,portal --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["node_indices"], "gltf");
  // The writer stores graph node n as glTF node n; the loader numbers nodes breadth-first, so
  // the replayed map is what makes these the file's indices: each must name a mesh node.
  const cullkit::Scene written = cullkit::open_scene("gen:rooms:n=200,seed=5");
  std::size_t total = 0;
  for (const auto& v : j["per_view"]) {
    for (const long long n : v["kept_nodes"].get<std::vector<long long>>()) {
      ASSERT_GE(n, 0);
      ASSERT_LT(static_cast<std::size_t>(n), written.graph.size());
      EXPECT_GE(written.graph.mesh(static_cast<cullkit::NodeId>(n)), 0)
          << "glTF node " << n << " has no mesh";
      ++total;
    }
  }
  EXPECT_GT(total, 0u);
  // The generated scene and the file hold the same objects: where a view is the same, the
  // oracle sees the same glTF nodes in both.
  const Result g =
      run_cli_stdout("validate gen:rooms:n=200,seed=5 --views 4 --size 64x48 --cull frustum,portal --json");
  ASSERT_EQ(g.code, 0);
  const nlohmann::json gj = nlohmann::json::parse(g.out);
  std::size_t same_views = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    if (gj["per_view"][i]["camera"]["view_projection"] != j["per_view"][i]["camera"]["view_projection"])
      continue;
    ++same_views;
    EXPECT_EQ(gj["per_view"][i]["oracle_visible_nodes"], j["per_view"][i]["oracle_visible_nodes"]) << i;
  }
  EXPECT_GT(same_views, 0u);
  std::remove(file.c_str());
}

// The occlusion-share fields of one record (per view or total), object or cluster level.
struct Share {
  long long survivors, hidden, culled;
  bool has_share;
  double share;
};

Share share_of(const nlohmann::json& j, const std::string& prefix) {
  for (const char* k : {"frustum_survivors", "hidden_survivors", "occlusion_culled", "occlusion_share"}) {
    EXPECT_TRUE(j.contains(prefix + k)) << prefix << k;
  }
  const auto& s = j[prefix + "occlusion_share"];
  return {j[prefix + "frustum_survivors"].get<long long>(), j[prefix + "hidden_survivors"].get<long long>(),
          j[prefix + "occlusion_culled"].get<long long>(), !s.is_null(), s.is_null() ? 0.0 : s.get<double>()};
}

// Per view and in total: H <= S, C <= H (no false culls), share = C / H in [0, 1] or null when
// H = 0, totals = sums of the views; returns the totals.
std::pair<Share, Share> check_shares(const nlohmann::json& j) {
  std::pair<Share, Share> sum{};
  for (const char* prefix : {"", "cluster_"}) {
    Share& acc = *prefix == '\0' ? sum.first : sum.second;
    for (const auto& v : j["per_view"]) {
      const Share s = share_of(v, prefix);
      EXPECT_LE(s.hidden, s.survivors) << prefix;
      EXPECT_LE(s.culled, s.hidden) << prefix;
      EXPECT_EQ(s.has_share, s.hidden > 0) << prefix;
      if (s.has_share) {
        EXPECT_NEAR(s.share, static_cast<double>(s.culled) / static_cast<double>(s.hidden), 1e-12);
        EXPECT_GE(s.share, 0.0);
        EXPECT_LE(s.share, 1.0);
      }
      acc.survivors += s.survivors;
      acc.hidden += s.hidden;
      acc.culled += s.culled;
    }
    const Share t = share_of(j["total"], prefix);
    EXPECT_EQ(t.survivors, acc.survivors) << prefix;
    EXPECT_EQ(t.hidden, acc.hidden) << prefix;
    EXPECT_EQ(t.culled, acc.culled) << prefix;
    EXPECT_EQ(t.has_share, t.hidden > 0) << prefix;
    if (t.has_share) {
      EXPECT_NEAR(t.share, static_cast<double>(t.culled) / static_cast<double>(t.hidden), 1e-12);
    }
    acc.has_share = t.has_share;
    acc.share = t.share;
  }
  return sum;
}

TEST(CliValidate, OcclusionShareObjects) {
  const Result r = run_cli_stdout(
      "validate gen:city:n=1500,seed=3 --views 12 --seed 2 --size 96x64 --cull frustum,occlusion --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const auto [objects, clusters] = check_shares(j);
  EXPECT_GT(objects.culled, 0) << "the occlusion stage culls hidden buildings";
  EXPECT_LT(objects.survivors, 12 * 1501) << "the frustum stage culls";
  EXPECT_GT(objects.hidden, objects.culled) << "and leaves some hidden survivors";
  EXPECT_EQ(clusters.survivors, 0);
  EXPECT_FALSE(clusters.has_share) << "no clusters: null share";
  // Survivors also match the other fields: kept = S - (units culled after the frustum stage).
  for (const auto& v : j["per_view"]) {
    EXPECT_EQ(v["frustum_survivors"].get<long long>(),
              j["total"]["objects"].get<long long>() - v["culled_by"]["frustum"].get<long long>());
    EXPECT_EQ(v["occlusion_culled"].get<long long>(), v["culled_by"]["occlusion"].get<long long>());
  }
}

TEST(CliValidate, OcclusionShareClusters) {
  const Result r = run_cli_stdout(
      "validate gen:scatter:n=600,seed=9,clustered=1 --views 10 --seed 4 --size 96x64 --cull "
      "frustum,occlusion "
      "--json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto [objects, clusters] = check_shares(nlohmann::json::parse(r.out));
  EXPECT_GT(clusters.survivors, 0);
  EXPECT_GT(clusters.hidden, 0);
  EXPECT_GT(clusters.culled, 0);
  EXPECT_TRUE(clusters.has_share);
}

TEST(CliValidate, UsageErrors) {
  EXPECT_EQ(run_cli_stdout("validate gen:city:n=50 --cull frustum,bogus").code, 2);
  EXPECT_EQ(run_cli_stdout("validate gen:city:n=50 --structure nonsense").code, 2);
  EXPECT_EQ(run_cli_stdout("validate gen:city:n=50 --size 0x5").code, 2);
  EXPECT_EQ(run_cli_stdout("validate /nonexistent/file.gltf").code, 1);
}

TEST(CliValidate, TextOutput) {
  const Result r =
      run_cli_stdout("validate gen:city:n=200,seed=1 --views 4 --size 48x32 --cull frustum,occlusion");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("total:"), std::string::npos);
  EXPECT_NE(r.out.find("false_culls 0"), std::string::npos);
  EXPECT_NE(r.out.find("occlusion_share "), std::string::npos);
  const std::size_t total = r.out.find("total:");
  EXPECT_NE(r.out.find("occlusion_share ", total), std::string::npos) << "in the total line too";
}

}  // namespace
