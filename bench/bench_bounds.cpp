// Bounding-volume construction throughput (points per second): AABB, Ritter and Welzl spheres,
// tight OBB, at sizes from cache-resident to far beyond the last-level cache.
#include <cullkit/scene/aabb.hpp>
#include <cullkit/scene/obb.hpp>
#include <cullkit/scene/sphere.hpp>

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

namespace {

// A rotated, anisotropic cloud: points inside an ellipsoid with a fraction on its surface, so the
// volumes have real work to do (no axis-aligned shortcut, non-trivial support sets).
const std::vector<glm::vec3>& cloud(std::size_t n) {
  static std::vector<std::vector<glm::vec3>> cache(3);
  const std::size_t slot = n <= 1000 ? 0 : (n <= 100000 ? 1 : 2);
  auto& pts = cache[slot];
  if (pts.size() == n) return pts;
  std::mt19937 rng(1234);
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const glm::mat3 rot =
      glm::mat3(glm::vec3(0.36f, 0.48f, -0.8f), glm::vec3(-0.8f, 0.6f, 0.0f), glm::vec3(0.48f, 0.64f, 0.6f));
  pts.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const glm::vec3 d = glm::normalize(glm::vec3(g(rng), g(rng), g(rng)));
    const float r = (i % 8 == 0) ? 1.0f : std::cbrt(u(rng));
    pts.push_back(glm::vec3(100, -20, 5) + rot * (d * r * glm::vec3(8.0f, 3.0f, 1.0f)));
  }
  return pts;
}

template <typename F>
void run(benchmark::State& state, F&& build) {
  const auto& pts = cloud(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    auto v = build(std::span<const glm::vec3>(pts));
    benchmark::DoNotOptimize(v);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * state.range(0));
}

void BM_Bounds_Aabb(benchmark::State& state) {
  run(state, [](auto p) { return cullkit::aabb_from_points(p); });
}
void BM_Bounds_SphereRitter(benchmark::State& state) {
  run(state, [](auto p) { return cullkit::sphere_from_points_ritter(p); });
}
void BM_Bounds_SphereWelzl(benchmark::State& state) {
  run(state, [](auto p) { return cullkit::sphere_from_points_welzl(p); });
}
void BM_Bounds_Obb(benchmark::State& state) {
  run(state, [](auto p) { return cullkit::obb_from_points(p); });
}

// Merging two OBBs (the per-node cost of refitting a hierarchy of oriented boxes).
void BM_Bounds_ObbMerge(benchmark::State& state) {
  const auto& pts = cloud(1000);
  std::vector<cullkit::Obb> boxes;
  for (std::size_t i = 0; i + 10 <= pts.size(); i += 10)
    boxes.push_back(cullkit::obb_from_points(std::span<const glm::vec3>(pts.data() + i, 10)));
  std::size_t i = 0;
  for (auto _ : state) {
    auto m = cullkit::merge(boxes[i % boxes.size()], boxes[(i * 7 + 3) % boxes.size()]);
    benchmark::DoNotOptimize(m);
    ++i;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

#define CULLKIT_BOUNDS_SIZES Arg(1000)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMicrosecond)
BENCHMARK(BM_Bounds_Aabb)->CULLKIT_BOUNDS_SIZES;
BENCHMARK(BM_Bounds_SphereRitter)->CULLKIT_BOUNDS_SIZES;
BENCHMARK(BM_Bounds_SphereWelzl)->CULLKIT_BOUNDS_SIZES;
BENCHMARK(BM_Bounds_Obb)->CULLKIT_BOUNDS_SIZES;
BENCHMARK(BM_Bounds_ObbMerge)->Unit(benchmark::kMicrosecond);

}  // namespace
