// depth_sort() gives exactly std::sort's (key, id) order, bucketed path and small-input path,
// on key sets that stress the bucketing: duplicates, +0, subnormals, +inf, narrow and wide ranges.
#include <cullkit/culling/depth_sort.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace {

using namespace cullkit;

struct Item {
  float depth;
  std::uint32_t id;
  bool operator==(const Item&) const = default;
};

std::vector<Item> reference_order(std::vector<Item> v) {
  std::sort(v.begin(), v.end(), [](const Item& a, const Item& b) {
    return a.depth < b.depth || (a.depth == b.depth && a.id < b.id);
  });
  return v;
}

std::vector<Item> sorted_by_depth_sort(std::vector<Item> v) {
  std::vector<Item> buffer(v.size());
  std::vector<std::uint32_t> buckets(depth_sort_max_buckets + 1);
  const std::span<Item> out = depth_sort(
      std::span<Item>(v), std::span<Item>(buffer), std::span<std::uint32_t>(buckets),
      [](const Item& i) { return i.depth; }, [](const Item& i) { return i.id; });
  return {out.begin(), out.end()};
}

std::vector<Item> make_items(std::size_t n, std::uint32_t seed, int kind) {
  std::mt19937 rng(seed);
  std::vector<Item> v(n);
  std::uniform_real_distribution<float> wide(-30.0f, 30.0f);  // log2 of the depth
  std::uniform_real_distribution<float> narrow(10.0f, 10.001f);
  std::uniform_int_distribution<int> few(0, 7);
  for (std::size_t i = 0; i < n; ++i) {
    float d = 0.0f;
    switch (kind) {
      case 0:
        d = std::exp2(wide(rng));
        break;  // many octaves
      case 1:
        d = narrow(rng);
        break;  // a few ulp-wide range
      case 2:
        d = static_cast<float>(few(rng));
        break;  // heavy ties, including +0
      default:  // extremes mixed in
        d = i % 5 == 0   ? std::numeric_limits<float>::infinity()
            : i % 5 == 1 ? std::numeric_limits<float>::denorm_min() * static_cast<float>(few(rng) + 1)
                         : std::exp2(wide(rng));
    }
    // Ids shuffled so ties must be broken by id, not by input position.
    v[i] = Item{d, static_cast<std::uint32_t>((i * 2654435761u) % 1000003u)};
  }
  return v;
}

TEST(DepthSort, EqualsComparisonSortOnEveryKeyShape) {
  for (int kind = 0; kind < 4; ++kind) {
    for (const std::size_t n : {0u, 1u, 100u, 4095u, 4096u, 50000u, 300000u}) {
      const auto items = make_items(n, 7u + static_cast<std::uint32_t>(kind), kind);
      const auto got = sorted_by_depth_sort(items);
      const auto want = reference_order(items);
      ASSERT_EQ(got.size(), want.size());
      const auto first_difference = std::mismatch(got.begin(), got.end(), want.begin()).first - got.begin();
      EXPECT_EQ(first_difference, static_cast<std::ptrdiff_t>(n)) << "kind " << kind << " n " << n;
    }
  }
}

TEST(DepthSort, SmallScratchFallsBackToComparisonSort) {
  auto items = make_items(10000, 3, 0);
  const auto expected = reference_order(items);
  std::vector<Item> buffer(10);  // too small for the bucketed pass
  std::vector<std::uint32_t> buckets(3);
  const std::span<Item> out = depth_sort(
      std::span<Item>(items), std::span<Item>(buffer), std::span<std::uint32_t>(buckets),
      [](const Item& i) { return i.depth; }, [](const Item& i) { return i.id; });
  EXPECT_EQ(out.data(), items.data());
  EXPECT_EQ(std::vector<Item>(out.begin(), out.end()), expected);
}

}  // namespace
