// detail::HugePageAllocator: large arrays are 2 MiB-aligned (so transparent huge pages can back
// them), small ones come from operator new aligned to a cache line, and the vector semantics are
// untouched.
#include <cullkit/spatial/detail/huge_page_allocator.hpp>

#include <gtest/gtest.h>

#include <cstdint>
#include <numeric>
#include <vector>

namespace {

using cullkit::detail::HugePageAllocator;

TEST(HugePageAllocator, LargeArraysAreHugePageAligned) {
  std::vector<std::uint32_t, HugePageAllocator<std::uint32_t>> big(3u << 20);  // 12 MiB
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(big.data()) % HugePageAllocator<std::uint32_t>::huge_page, 0u);
  std::iota(big.begin(), big.end(), 0u);
  EXPECT_EQ(big.back(), (3u << 20) - 1u);
  // From the threshold up (here 1.5 MiB) too.
  std::vector<char, HugePageAllocator<char>> mid(HugePageAllocator<char>::huge_threshold * 3 / 2);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(mid.data()) % HugePageAllocator<char>::huge_page, 0u);
}

TEST(HugePageAllocator, SmallArraysAndGrowthKeepTheirValues) {
  std::vector<double, HugePageAllocator<double>> v;
  for (int i = 0; i < 400000; ++i) v.push_back(0.5 * i);  // grows from bytes past 2 MiB
  for (int i = 0; i < 400000; i += 9973) EXPECT_EQ(v[static_cast<std::size_t>(i)], 0.5 * i);
  std::vector<double, HugePageAllocator<double>> small(10, 1.0);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(small.data()) % 64, 0u);  // a cache line
  v = small;                                                           // copy across size classes
  EXPECT_EQ(v.size(), 10u);
  EXPECT_EQ(v[9], 1.0);
}

TEST(HugePageAllocator, AbsurdCountsThrow) {
  HugePageAllocator<std::uint64_t> a;
  EXPECT_THROW((void)a.allocate(static_cast<std::size_t>(-1) / 4), std::bad_alloc);
}

}  // namespace
