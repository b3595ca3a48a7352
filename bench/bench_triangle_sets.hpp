#pragma once
// The shared depth-fill triangle sets (../shared/bench, N x 3 x (x, y, z, w) float32 clip-space
// vertices, see its README), loaded once per process and shared by every fill-rate benchmark so
// that all rasterizers draw the same bytes in one run.
#include <glm/glm.hpp>

#include "test_data.hpp"

#include <cstddef>
#include <fstream>
#include <map>
#include <vector>

namespace cullkit::bench {

/// File names of the sets in ../shared/bench.
inline const char* const triangle_sets[] = {"tri-small-100k.f32", "tri-medium-100k.f32", "tri-large-10k.f32"};
/// Number of sets.
inline constexpr int triangle_set_count = 3;
/// Fill-rate target sizes (width, height).
inline const int fill_sizes[][2] = {{512, 256}, {1920, 1080}};

/// Set i (3 consecutive vertices per triangle), or nullptr when the shared data or the file is
/// absent (the caller skips with a message). Cached: later calls return the same vector.
inline const std::vector<glm::vec4>* load_triangle_set(int i) {
  static std::map<int, std::vector<glm::vec4>> cache;
  if (auto it = cache.find(i); it != cache.end()) return &it->second;
  const auto dir = test::shared_data_dir();
  if (!dir) return nullptr;
  std::ifstream f(*dir / "bench" / triangle_sets[i], std::ios::binary | std::ios::ate);
  if (!f) return nullptr;
  const auto bytes = std::size_t(f.tellg());
  std::vector<glm::vec4> v(bytes / 16);
  f.seekg(0);
  f.read(reinterpret_cast<char*>(v.data()), std::streamsize(v.size() * 16));
  return &(cache[i] = std::move(v));
}

}  // namespace cullkit::bench
