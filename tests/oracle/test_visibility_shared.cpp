// Zero false culls against the Embree oracle on every shared glTF scene (manifest.json), every
// structure and stage; tightness printed.
#include <cullkit/scene/gltf_loader.hpp>

#include <nlohmann/json.hpp>

#include <fstream>

#include "test_visibility_common.hpp"

namespace cullkit {
namespace {

TEST(VisibilityShared, EverySharedScene) {
  CULLKIT_REQUIRE_SHARED_DATA(data);
  std::ifstream in(data / "scenes" / "manifest.json");
  ASSERT_TRUE(in.good());
  const nlohmann::json manifest = nlohmann::json::parse(in);
  std::size_t scenes = 0, runs = 0;
  for (const auto& entry : manifest) {
    const std::string name = entry.at("name").get<std::string>();
    const auto file = data / "scenes" / name / entry.at("main").get<std::string>();
    SCOPED_TRACE(name);
    const Scene scene = load_gltf(file);
    const std::size_t views = 200 / static_cast<std::size_t>(test::sanitizer_divisor());
    runs += test::run_sweep(name, scene, test::standard_cases(!scene.cells.empty()), views, 100 + scenes);
    ++scenes;
  }
  EXPECT_GE(scenes, 11u);
  EXPECT_GT(runs, 0u);
}

}  // namespace
}  // namespace cullkit
