// Generated triangle sets for the ray comparisons with Embree (seeded, self-contained).
#pragma once
#include <glm/glm.hpp>

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace cullkit::test {

/// A named world-space triangle list.
struct TriangleSet {
  std::string name;
  std::vector<glm::vec3> positions;
  std::vector<std::uint32_t> indices;
};

/// Bumpy n x n heightfield (shared edges and vertices everywhere).
inline TriangleSet heightfield(int n, std::uint32_t seed) {
  TriangleSet s{"heightfield", {}, {}};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> h(-2.0f, 2.0f);
  for (int z = 0; z <= n; ++z) {
    for (int x = 0; x <= n; ++x) {
      s.positions.emplace_back(static_cast<float>(x), h(rng) + std::sin(0.3f * static_cast<float>(x)) * 3.0f,
                               static_cast<float>(z));
    }
  }
  const auto at = [n](int x, int z) { return static_cast<std::uint32_t>(z * (n + 1) + x); };
  for (int z = 0; z < n; ++z) {
    for (int x = 0; x < n; ++x) {
      for (std::uint32_t i :
           {at(x, z), at(x, z + 1), at(x + 1, z), at(x + 1, z), at(x, z + 1), at(x + 1, z + 1)}) {
        s.indices.push_back(i);
      }
    }
  }
  return s;
}

/// Random triangles of mixed sizes in a cube (overlapping, intersecting, some slivers).
inline TriangleSet triangle_soup(int n, std::uint32_t seed) {
  TriangleSet s{"soup", {}, {}};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> pos(-50.0f, 50.0f);
  std::uniform_real_distribution<float> lg(-1.0f, 1.0f);
  std::normal_distribution<float> g(0.0f, 1.0f);
  for (int i = 0; i < n; ++i) {
    const glm::vec3 c(pos(rng), pos(rng), pos(rng));
    const float size = 3.0f * std::pow(10.0f, lg(rng));
    for (int k = 0; k < 3; ++k) {
      s.positions.push_back(c + size * glm::vec3(g(rng), g(rng), g(rng)));
      s.indices.push_back(static_cast<std::uint32_t>(s.positions.size() - 1));
    }
  }
  return s;
}

/// Closed axis-aligned boxes on a ground grid (shared edges within each box, many axis planes).
inline TriangleSet box_city(int n, std::uint32_t seed) {
  TriangleSet s{"city", {}, {}};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> height(1.0f, 30.0f);
  const int side = static_cast<int>(std::ceil(std::sqrt(static_cast<float>(n))));
  for (int i = 0; i < n; ++i) {
    const glm::vec3 lo(static_cast<float>(i % side) * 10.0f, 0.0f, static_cast<float>(i / side) * 10.0f);
    const glm::vec3 hi = lo + glm::vec3(7.0f, height(rng), 7.0f);
    const auto base = static_cast<std::uint32_t>(s.positions.size());
    for (int c = 0; c < 8; ++c)
      s.positions.emplace_back((c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z);
    const std::uint32_t quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                       {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& q : quads) {
      for (std::uint32_t k : {q[0], q[1], q[2], q[0], q[2], q[3]}) s.indices.push_back(base + k);
    }
  }
  // Ground plane under the city.
  const auto base = static_cast<std::uint32_t>(s.positions.size());
  const float e = static_cast<float>(side) * 10.0f;
  s.positions.insert(s.positions.end(),
                     {{-5.0f, 0.0f, -5.0f}, {e, 0.0f, -5.0f}, {-5.0f, 0.0f, e}, {e, 0.0f, e}});
  for (std::uint32_t k : {0u, 2u, 1u, 1u, 2u, 3u}) s.indices.push_back(base + k);
  return s;
}

/// Flat grid on integer coordinates in three orthogonal planes (rays along the axes meet edges
/// and vertices exactly).
inline TriangleSet axis_grid(int n) {
  TriangleSet s{"axis-grid", {}, {}};
  for (int plane = 0; plane < 3; ++plane) {
    const auto base = static_cast<std::uint32_t>(s.positions.size());
    for (int b = 0; b <= n; ++b) {
      for (int a = 0; a <= n; ++a) {
        glm::vec3 p(0.0f);
        p[plane] = static_cast<float>(n / 2);
        p[(plane + 1) % 3] = static_cast<float>(a);
        p[(plane + 2) % 3] = static_cast<float>(b);
        s.positions.push_back(p);
      }
    }
    const auto at = [&](int a, int b) { return base + static_cast<std::uint32_t>(b * (n + 1) + a); };
    for (int b = 0; b < n; ++b) {
      for (int a = 0; a < n; ++a) {
        for (std::uint32_t i :
             {at(a, b), at(a + 1, b), at(a + 1, b + 1), at(a, b), at(a + 1, b + 1), at(a, b + 1)}) {
          s.indices.push_back(i);
        }
      }
    }
  }
  return s;
}

}  // namespace cullkit::test
