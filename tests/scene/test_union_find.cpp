// DisjointSets against components labelled by a graph search over the same random edges: same
// partition, and every root is the smallest element of its set whatever the order of unions.
#include <cullkit/scene/union_find.hpp>

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <utility>
#include <vector>

namespace cullkit {
namespace {

// Component label = smallest vertex reachable, by depth-first search.
std::vector<std::uint32_t> brute_components(
    std::size_t n, const std::vector<std::pair<std::uint32_t, std::uint32_t>>& edges) {
  std::vector<std::vector<std::uint32_t>> adj(n);
  for (const auto& [a, b] : edges) {
    adj[a].push_back(b);
    adj[b].push_back(a);
  }
  std::vector<std::uint32_t> label(n, UINT32_MAX);
  for (std::uint32_t s = 0; s < n; ++s) {  // ascending, so the first to reach is the smallest
    if (label[s] != UINT32_MAX) continue;
    std::vector<std::uint32_t> stack{s};
    label[s] = s;
    while (!stack.empty()) {
      const std::uint32_t v = stack.back();
      stack.pop_back();
      for (const std::uint32_t w : adj[v]) {
        if (label[w] == UINT32_MAX) {
          label[w] = s;
          stack.push_back(w);
        }
      }
    }
  }
  return label;
}

TEST(UnionFind, MatchesGraphSearch) {
  for (std::uint32_t seed = 1; seed <= 30; ++seed) {
    std::mt19937 rng(seed);
    const std::size_t n = 1 + rng() % 300;
    std::uniform_int_distribution<std::uint32_t> pick(0, static_cast<std::uint32_t>(n - 1));
    std::vector<std::pair<std::uint32_t, std::uint32_t>> edges(rng() % (n + 1));
    for (auto& e : edges) e = {pick(rng), pick(rng)};
    DisjointSets sets(n);
    for (const auto& [a, b] : edges) sets.unite(a, b);
    const std::vector<std::uint32_t> label = brute_components(n, edges);
    for (std::uint32_t v = 0; v < n; ++v) EXPECT_EQ(sets.find(v), label[v]) << "seed " << seed << " v " << v;
  }
}

TEST(UnionFind, SingletonsAndChain) {
  DisjointSets sets(5);
  for (std::uint32_t v = 0; v < 5; ++v) EXPECT_EQ(sets.find(v), v);
  sets.unite(4, 3);
  sets.unite(3, 2);
  EXPECT_EQ(sets.find(4), 2u);
  EXPECT_EQ(sets.find(1), 1u);
  sets.unite(1, 4);
  EXPECT_EQ(sets.find(2), 1u);
  EXPECT_EQ(sets.find(0), 0u);
}

}  // namespace
}  // namespace cullkit
