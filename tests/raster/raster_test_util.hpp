#pragma once
// Shared helpers of the raster tests: seeded geometry in clip space.
#include <cullkit/raster/camera.hpp>

#include <glm/glm.hpp>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace cullkit::test {

/// A jittered grid tiling NDC [-ext, ext]^2 (ext > 1 covers the whole screen), 2 triangles per
/// cell with a random diagonal, every vertex multiplied by a random w in [1, 8] (same NDC).
/// jitter is in cell units (<= 0.2 keeps every cell convex, so both diagonals tile it). Counter-clockwise in
/// NDC.
inline std::vector<glm::vec4> jittered_grid(int cells_x, int cells_y, float ext, float jitter,
                                            std::uint32_t seed, bool random_w = true) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::uniform_real_distribution<float> wdist(1.0f, 8.0f);
  std::uniform_real_distribution<float> zdist(-0.9f, 0.9f);
  std::vector<glm::vec4> verts((cells_x + 1) * (cells_y + 1));
  for (int j = 0; j <= cells_y; ++j) {
    for (int i = 0; i <= cells_x; ++i) {
      float x = -ext + 2.0f * ext * float(i) / float(cells_x);
      float y = -ext + 2.0f * ext * float(j) / float(cells_y);
      if (i > 0 && i < cells_x) x += jitter * u(rng) * 2.0f * ext / float(cells_x);
      if (j > 0 && j < cells_y) y += jitter * u(rng) * 2.0f * ext / float(cells_y);
      const float w = random_w ? wdist(rng) : 1.0f;
      verts[j * (cells_x + 1) + i] = glm::vec4(x * w, y * w, zdist(rng) * w, w);
    }
  }
  std::vector<glm::vec4> tris;
  std::bernoulli_distribution coin(0.5);
  for (int j = 0; j < cells_y; ++j) {
    for (int i = 0; i < cells_x; ++i) {
      const glm::vec4 a = verts[j * (cells_x + 1) + i], b = verts[j * (cells_x + 1) + i + 1];
      const glm::vec4 c = verts[(j + 1) * (cells_x + 1) + i + 1], d = verts[(j + 1) * (cells_x + 1) + i];
      if (coin(rng)) {
        tris.insert(tris.end(), {a, b, c, a, c, d});
      } else {
        tris.insert(tris.end(), {a, b, d, b, c, d});
      }
    }
  }
  return tris;
}

/// Unit icosphere subdivided `levels` times (radius 1, outward counter-clockwise faces).
inline void icosphere(int levels, std::vector<glm::vec3>& pos, std::vector<std::uint32_t>& idx) {
  const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
  pos = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
         {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : pos) p = glm::normalize(p);
  idx = {0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4,  11, 10, 2,  10, 7, 6, 7, 1, 8,
         3, 9,  4, 3, 4, 2, 3, 2, 6, 3, 6, 8,  3, 8,  9,  4, 9, 5, 2, 4,  11, 6,  2,  10, 8,  6, 7, 9, 8, 1};
  for (int l = 0; l < levels; ++l) {
    std::vector<std::uint32_t> next;
    std::vector<std::pair<std::uint64_t, std::uint32_t>> cache;
    auto mid = [&](std::uint32_t a, std::uint32_t b) {
      const std::uint64_t key = a < b ? (std::uint64_t(a) << 32 | b) : (std::uint64_t(b) << 32 | a);
      for (const auto& [k, v] : cache)
        if (k == key) return v;
      pos.push_back(glm::normalize(pos[a] + pos[b]));
      cache.emplace_back(key, std::uint32_t(pos.size() - 1));
      return std::uint32_t(pos.size() - 1);
    };
    for (std::size_t i = 0; i < idx.size(); i += 3) {
      const std::uint32_t a = idx[i], b = idx[i + 1], c = idx[i + 2];
      const std::uint32_t ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
      next.insert(next.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
    }
    idx = std::move(next);
  }
}

}  // namespace cullkit::test
