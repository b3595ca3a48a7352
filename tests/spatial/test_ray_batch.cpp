// RayBatchMode scheduling: which batches of the ray layouts are traced interleaved. (That every
// mode gives the single-ray answers is tested per layout in tests/oracle.)
#include <cullkit/spatial/ray_batch.hpp>

#include <gtest/gtest.h>

namespace {

using namespace cullkit;

TEST(RayBatch, AutomaticInterleavesFromTheThresholdOnly) {
  EXPECT_FALSE(batch_interleaves(RayBatchMode::automatic, 0));
  EXPECT_FALSE(batch_interleaves(RayBatchMode::automatic, ray_interleave_min_bytes - 1));
  EXPECT_TRUE(batch_interleaves(RayBatchMode::automatic, ray_interleave_min_bytes));
  EXPECT_TRUE(batch_interleaves(RayBatchMode::automatic, std::size_t{1} << 40));
}

TEST(RayBatch, ExplicitModesIgnoreTheSize) {
  for (const std::size_t bytes : {std::size_t{0}, ray_interleave_min_bytes, std::size_t{1} << 40}) {
    EXPECT_TRUE(batch_interleaves(RayBatchMode::interleaved, bytes));
    EXPECT_FALSE(batch_interleaves(RayBatchMode::sequential, bytes));
  }
  static_assert(ray_stream_width >= 2, "interleaving needs rays to switch between");
}

}  // namespace
