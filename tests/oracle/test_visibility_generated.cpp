// Zero false culls against the Embree oracle on generated city, rooms and scatter scenes, every
// structure and stage; tightness printed.
#include <cullkit/scene/open_scene.hpp>

#include "test_visibility_common.hpp"

namespace cullkit {
namespace {

std::size_t views_per_scene() {
  return 200 / static_cast<std::size_t>(test::sanitizer_divisor());
}

TEST(VisibilityGenerated, City) {
  const Scene scene = open_scene("gen:city:n=1500,seed=3");
  EXPECT_GT(test::run_sweep("city-1500", scene, test::standard_cases(false), views_per_scene(), 1), 0u);
}

TEST(VisibilityGenerated, Rooms) {
  const Scene scene = open_scene("gen:rooms:n=800,seed=5");
  ASSERT_FALSE(scene.cells.empty());
  EXPECT_GT(test::run_sweep("rooms-800", scene, test::standard_cases(true), views_per_scene(), 2), 0u);
}

TEST(VisibilityGenerated, Scatter) {
  const Scene scene = open_scene("gen:scatter:n=2000,seed=7");
  EXPECT_GT(test::run_sweep("scatter-2000", scene, test::standard_cases(false), views_per_scene(), 3), 0u);
}

TEST(VisibilityGenerated, ScatterClustered) {
  const Scene scene = open_scene("gen:scatter:n=1000,seed=9,clustered=1");
  EXPECT_GT(
      test::run_sweep("scatter-clustered", scene, test::standard_cases(false), views_per_scene() / 2, 4), 0u);
}

}  // namespace
}  // namespace cullkit
