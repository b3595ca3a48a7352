// The malformed-glTF corpus (../shared/bad-gltf, expected.tsv): error-structural files fail with
// a LoadError naming the file, valid and valid-with-warnings files load, error-semantic files
// either fail with a LoadError or load with at least one warning and finite bounds.
#include "test_data.hpp"

#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/load_error.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct CorpusFile {
  std::string file;      ///< Path relative to bad-gltf/.
  std::string expected;  ///< error-structural | error-semantic | valid | valid-with-warnings.
};

std::vector<CorpusFile> corpus() {
  std::vector<CorpusFile> files;
  if (const auto dir = cullkit::test::shared_data_dir()) {
    std::ifstream in(*dir / "bad-gltf" / "expected.tsv");
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::istringstream fields(line);
      CorpusFile f;
      std::getline(fields, f.file, '\t');
      std::getline(fields, f.expected, '\t');
      if (!f.file.empty()) files.push_back(f);
    }
  }
  if (files.empty()) files.push_back({"shared_data_absent", ""});
  return files;
}

/// Structural errors the issue itself overrides: a missing texture image only costs a warning
/// ("textures missing ... still loads its geometry, with a warning").
const std::set<std::string> kMissingTextureIsWarning = {"validator/image/not_found.gltf"};

bool finite_box(const cullkit::Aabb& b) {
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(b.min[k]) || !std::isfinite(b.max[k])) return false;
  }
  return true;
}

/// Every world-space subtree box is finite or empty, and every mesh vertex is finite.
void expect_sane(const cullkit::Scene& scene) {
  for (cullkit::NodeId n = 0; n < scene.graph.size(); ++n) {
    const auto& box = scene.graph.subtree_bounds(n).aabb;
    EXPECT_TRUE(box.empty() ? !std::isnan(box.min.x) : finite_box(box)) << "node " << n;
    EXPECT_TRUE(scene.graph.parent(n) == cullkit::invalid_node || scene.graph.parent(n) < n);
  }
  for (const auto& m : scene.meshes) {
    for (const auto& p : m.primitives) {
      for (const auto& v : p.positions)
        EXPECT_TRUE(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z));
      for (const auto i : p.indices) ASSERT_LT(i, p.positions.size());
    }
  }
}

class BadGltf : public ::testing::TestWithParam<CorpusFile> {};

TEST_P(BadGltf, BehavesAsExpected) {
  CULLKIT_REQUIRE_SHARED_DATA(shared);
  const CorpusFile& f = GetParam();
  const auto path = shared / "bad-gltf" / f.file;
  const bool must_fail = f.expected == "error-structural" && kMissingTextureIsWarning.count(f.file) == 0;
  try {
    const cullkit::Scene scene = cullkit::load_gltf(path);
    EXPECT_FALSE(must_fail) << f.file << " loaded but is " << f.expected;
    if (f.expected == "error-semantic" || kMissingTextureIsWarning.count(f.file) != 0) {
      EXPECT_FALSE(scene.warnings.empty()) << f.file << " (" << f.expected << ") loaded without a warning";
    }
    expect_sane(scene);
  } catch (const cullkit::LoadError& e) {
    EXPECT_TRUE(f.expected == "error-structural" || f.expected == "error-semantic")
        << f.file << " (" << f.expected << ") was refused: " << e.what();
    const std::string what = e.what();
    EXPECT_NE(what.find(path.string()), std::string::npos) << "message does not name the file: " << what;
    EXPECT_FALSE(e.reason().empty());
  }
}

std::string file_name(const ::testing::TestParamInfo<CorpusFile>& info) {
  std::string name;
  for (const char c : info.param.file) name += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return name;
}

INSTANTIATE_TEST_SUITE_P(ExpectedTsv, BadGltf, ::testing::ValuesIn(corpus()), file_name);

TEST(BadGltfSpecifics, ErrorsNameTheJsonPath) {
  CULLKIT_REQUIRE_SHARED_DATA(shared);
  const struct {
    const char* file;
    const char* path;
  } cases[] = {
      {"validator/node/node_loop.gltf", "nodes["},
      {"validator/node/node_parent_override.gltf", "nodes[1].children[0]"},
      {"validator/node/unresolved_mesh.gltf", "nodes[0].mesh"},
      {"validator/scene/non_root_node.gltf", "scenes[0].nodes["},
      {"validator/mesh_data/index_buffer_oob.gltf", ".indices"},
      {"validator/root/invalid_collection_type.gltf", "samplers"},
  };
  for (const auto& c : cases) {
    try {
      (void)cullkit::load_gltf(shared / "bad-gltf" / c.file);
      ADD_FAILURE() << c.file << " loaded";
    } catch (const cullkit::LoadError& e) {
      EXPECT_NE(e.json_path().find(c.path), std::string::npos) << c.file << ": " << e.what();
    }
  }
}

}  // namespace
