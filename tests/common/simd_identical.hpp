#pragma once
// Test support (not installed): one draw_clip() at every SIMD level, each into a fresh buffer,
// checked to give the first level's depth bits and counters (the span fill and the prefilter
// promise identical results whatever the level).
#include <cullkit/raster/occlusion_buffer.hpp>

#include <gtest/gtest.h>

#include <cstring>
#include <initializer_list>
#include <span>
#include <vector>

namespace cullkit::test {

/// Draws `tris` into a fresh size.x x size.y OcclusionBuffer at each of `levels` (begin(near,
/// mode), one draw_clip), expects every level's depth bits and triangle, rejected, clipped and
/// tiles-touched counters equal to the first level's, and returns the first level's in `depth`
/// and `stats`. Call under ASSERT_NO_FATAL_FAILURE.
inline void expect_identical_at_levels(std::span<const glm::vec4> tris, glm::ivec2 size, float near,
                                       OcclusionProjection mode, std::initializer_list<SimdLevel> levels,
                                       std::vector<float>& depth, OccluderDrawStats& stats) {
  std::vector<std::vector<float>> depths;
  std::vector<OccluderDrawStats> all;
  for (const SimdLevel level : levels) {
    OcclusionBuffer buf;
    ASSERT_EQ(buf.resize(size.x, size.y, level), RasterStatus::ok);
    ASSERT_EQ(buf.begin(near, mode), RasterStatus::ok);
    ASSERT_EQ(buf.draw_clip(tris), RasterStatus::ok);
    depths.emplace_back(static_cast<std::size_t>(size.x) * static_cast<std::size_t>(size.y));
    ASSERT_TRUE(buf.read_depth(depths.back()));
    all.push_back(buf.stats());
  }
  ASSERT_FALSE(depths.empty());
  for (std::size_t k = 1; k < depths.size(); ++k) {
    EXPECT_EQ(std::memcmp(depths[0].data(), depths[k].data(), depths[0].size() * sizeof(float)), 0) << k;
    EXPECT_EQ(all[k].triangles, all[0].triangles);
    EXPECT_EQ(all[k].rejected, all[0].rejected);
    EXPECT_EQ(all[k].clipped, all[0].clipped);
    EXPECT_EQ(all[k].tiles_touched, all[0].tiles_touched);
  }
  depth = std::move(depths[0]);
  stats = all[0];
}

}  // namespace cullkit::test
