// The occlusion prefilter (raster/src/occlusion_prefilter.hpp) against the double-precision
// reference: every triangle it rejects is one the reference rejects (drawn alone at
// SimdLevel::scalar, which never prefilters, it touches no tile and counts as rejected), and
// draw_clip gives bit-identical buffers and identical counters with and without it. draw_clip
// prefilters orthographic draws only (perspective ones take the span fill), so the reference is
// run orthographic, on the same screen triangles re-encoded.
#include "../../raster/src/occlusion_prefilter.hpp"

#include <cullkit/raster/occlusion_buffer.hpp>
#include <cullkit/scene/cpu_features.hpp>

#include <gtest/gtest.h>

#include "simd_identical.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace cullkit {
namespace {

constexpr float near_w = 0.5f;

// Clip-space triangles around the prefilter's thresholds on a width x height screen: sizes from
// a tenth of a pixel to ten pixels (log-uniform), slivers, some reaching before the near plane,
// a few far outside the screen or with huge or non-finite coordinates.
std::vector<glm::vec4> threshold_soup(int count, int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<glm::vec4> tris;
  for (int t = 0; t < count; ++t) {
    const float cx = -1.2f + 2.4f * u(rng), cy = -1.2f + 2.4f * u(rng);
    const float size = 0.1f * std::pow(100.0f, u(rng));  // pixels
    const float sliver = u(rng) < 0.2f ? 0.01f + 0.2f * u(rng) : 1.0f;
    const float dir = 6.2831853f * u(rng);
    glm::vec2 ndc[3];
    for (int k = 0; k < 3; ++k) {
      const float a = dir + 6.2831853f * (static_cast<float>(k) / 3.0f + 0.1f * u(rng));
      const float r = size * (0.5f + u(rng));
      const float across = k == 1 ? sliver : 1.0f;
      ndc[k] = {cx + 2.0f * r * std::cos(a) / static_cast<float>(width),
                cy + 2.0f * across * r * std::sin(a) / static_cast<float>(height)};
    }
    for (int k = 0; k < 3; ++k) {
      float w = u(rng) < 0.05f ? 0.2f + 0.6f * u(rng) : 0.5f + 9.5f * u(rng);
      glm::vec4 c(ndc[k].x * w, ndc[k].y * w, 0.5f * w, w);
      const float special = u(rng);
      if (special < 0.005f) c.x = std::numeric_limits<float>::quiet_NaN();
      if (special > 0.995f) c.x *= 1e30f;
      tris.push_back(c);
    }
  }
  return tris;
}

TEST(OcclusionPrefilter, RejectsOnlyWhatTheReferenceRejects) {
  for (const auto& size : {glm::ivec2(512, 256), glm::ivec2(203, 117), glm::ivec2(1920, 1080)}) {
    const std::vector<glm::vec4> tris =
        threshold_soup(4000, size.x, size.y, 7u + static_cast<unsigned>(size.x));
    OcclusionBuffer ref;
    ASSERT_EQ(ref.resize(size.x, size.y, SimdLevel::scalar), RasterStatus::ok);
    ASSERT_EQ(ref.simd(), SimdLevel::scalar);
    // Orthographic: the soup's z = w / 2 encodes to w' = 1 / 3.25, beyond the near plane 1/4.
    const OcclusionProjection mode = OcclusionProjection::orthographic_standard;
    std::vector<glm::vec4> encoded(tris.size());
    for (std::size_t i = 0; i < tris.size(); ++i) encoded[i] = encode_occlusion_clip(tris[i], mode);
    const double near = 0.25 * (1.0 + 1e-6);
    float nw = static_cast<float>(near);
    if (static_cast<double>(nw) < near) nw = std::nextafter(nw, 1.0f);
    const detail::OcclusionPrefilterParams params{0.5f * static_cast<float>(size.x),
                                                  0.5f * static_cast<float>(size.y), nw};
    constexpr int lanes = detail::occlusion_prefilter_lanes;
    int prefiltered = 0, passed = 0, passed_drawn = 0;
    for (std::size_t t = 0; t + 3 * lanes <= tris.size(); t += 3 * lanes) {
      const std::uint32_t base = detail::occlusion_prefilter(&encoded[t], params);
      if (cpu_has_avx2()) {
        ASSERT_EQ(detail::occlusion_prefilter_avx2(&encoded[t], params), base);
      }
      for (int l = 0; l < lanes; ++l) {
        ASSERT_EQ(ref.begin(0.25f, mode), RasterStatus::ok);
        const std::size_t first = t + 3 * static_cast<std::size_t>(l);
        ASSERT_EQ(ref.draw_clip(std::span<const glm::vec4>(&tris[first], 3)), RasterStatus::ok);
        const bool rejected = ref.stats().rejected == 1 && ref.stats().tiles_touched == 0;
        if (((base >> l) & 1u) == 0) {
          ++prefiltered;
          EXPECT_TRUE(rejected) << "triangle " << first / 3 << " at " << size.x << "x" << size.y;
        } else {
          ++passed;
          passed_drawn += rejected ? 0 : 1;
        }
      }
    }
    // Both outcomes occur, and most passed triangles do draw (the bounds are not loose).
    EXPECT_GT(prefiltered, 1000) << size.x;
    EXPECT_GT(passed_drawn, 200) << size.x;
    EXPECT_GT(passed_drawn * 10, passed * 6) << size.x << ": " << passed_drawn << " of " << passed;
  }
}

TEST(OcclusionPrefilter, DrawClipIsIdenticalWithAndWithoutIt) {
  // Perspective, and orthographic (vertices re-encoded, near plane 1/4, coverage slack) at 203x117.
  for (const auto& size : {glm::ivec3(512, 256, 0), glm::ivec3(203, 117, 0), glm::ivec3(203, 117, 1)}) {
    const OcclusionProjection mode =
        size.z == 0 ? OcclusionProjection::perspective : OcclusionProjection::orthographic_standard;
    const float near = size.z == 0 ? near_w : 0.25f;
    const std::vector<glm::vec4> tris =
        threshold_soup(20001, size.x, size.y, 3u + static_cast<unsigned>(size.y));
    std::vector<float> depth;
    OccluderDrawStats stats;
    ASSERT_NO_FATAL_FAILURE(test::expect_identical_at_levels(
        tris, glm::ivec2(size), near, mode,
        {SimdLevel::scalar, SimdLevel::sse41, SimdLevel::avx2, SimdLevel::avx512}, depth, stats));
    EXPECT_EQ(stats.triangles, 20001u);
    std::size_t covered = 0;
    for (float d : depth) covered += d != std::numeric_limits<float>::infinity();
    EXPECT_GT(covered, 1000u);
  }
}

}  // namespace
}  // namespace cullkit
