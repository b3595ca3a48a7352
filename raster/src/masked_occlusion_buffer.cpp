// MaskedOcclusionBuffer (masked_occlusion_buffer.hpp): sizing, the draw loop (batches of eight to
// the float span fill of the buffer's SIMD level, the rest to the double-precision reference),
// and the queries. The tile update is order-dependent in how tight it stays, never in being
// conservative.
#include <cullkit/raster/depth_rasterizer.hpp>
#include <cullkit/raster/masked_occlusion_buffer.hpp>

#include "depth_readback.hpp"
#include "masked_reference_triangle.hpp"
#include "masked_span_fill.hpp"
#include "occludee_threshold.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace cullkit {
namespace {

constexpr float inf = std::numeric_limits<float>::infinity();
static_assert(MaskedOcclusionBuffer::tile_width == detail::masked_tile_width &&
              MaskedOcclusionBuffer::tile_height == detail::masked_tile_height);

}  // namespace

RasterStatus MaskedOcclusionBuffer::resize(int width, int height, SimdLevel simd) {
  if (width < 1 || height < 1 || width > 4096 || height > 4096) return RasterStatus::bad_argument;
  width_ = width, height_ = height;
  tiles_x_ = (width + tile_width - 1) / tile_width;
  tiles_y_ = (height + tile_height - 1) / tile_height;
  simd_ = resolve_simd_level(simd);
  const std::size_t tiles = static_cast<std::size_t>(tiles_x_) * static_cast<std::size_t>(tiles_y_);
  // One 64-byte line per tile: the storage over-allocated by a line and its start aligned.
  storage_.assign((tiles + 1) * detail::masked_tile_words, 0u);
  const std::size_t misalign = reinterpret_cast<std::uintptr_t>(storage_.data()) % 64u;
  first_tile_ = misalign == 0 ? 0 : (64u - misalign) / sizeof(std::uint32_t);
  return begin(near_);
}

RasterStatus MaskedOcclusionBuffer::begin(float near) {
  if (!(near > 0.0f) || !std::isfinite(near)) return RasterStatus::bad_argument;
  near_ = near;
  stats_ = {};
  std::fill(storage_.begin(), storage_.end(), 0u);  // every mask empty, z0 = z1 = 0.0f
  return RasterStatus::ok;
}

RasterStatus MaskedOcclusionBuffer::draw_clip(std::span<const glm::vec4> clip) {
  if (clip.size() % 3 != 0) return RasterStatus::bad_index;
  if (width_ == 0) return RasterStatus::ok;
  // The fast path takes vertices at w >= near_, wholly beyond the near plane.
  const detail::MaskedTiles tiles{storage_.data() + first_tile_, width_, height_, tiles_x_, near_};
  using Fill = detail::MaskedSpanFillResult (*)(const glm::vec4*, int, const detail::MaskedTiles&);
  Fill fill = detail::masked_span_fill_scalar;
  if (simd_ == SimdLevel::avx512) {
    fill = detail::masked_span_fill_avx512;
  } else if (simd_ == SimdLevel::avx2) {
    fill = detail::masked_span_fill_avx2;
  } else if (simd_ == SimdLevel::sse41) {
    fill = detail::masked_span_fill_sse41;
  }
  detail::for_each_span_batch(clip, [&](const glm::vec4* v, int count) {
    const detail::MaskedSpanFillResult r = fill(v, count, tiles);
    stats_.triangles += static_cast<std::uint64_t>(count);
    stats_.rejected += r.rejected;
    stats_.tiles_touched += r.tiles_touched;
    for (std::uint32_t left = r.reference; left != 0; left &= left - 1) {
      const int l = __builtin_ctz(left);
      ++stats_.reference;
      const detail::MaskedReferenceOutcome outcome = detail::masked_reference_triangle(
          v + 3 * l, tiles, static_cast<double>(near_), stats_.tiles_touched);
      if (outcome != detail::MaskedReferenceOutcome::drawn) ++stats_.rejected;
    }
  });
  return RasterStatus::ok;
}

const std::uint32_t* MaskedOcclusionBuffer::tile_words(std::size_t t) const noexcept {
  return storage_.data() + first_tile_ + t * detail::masked_tile_words;
}

float MaskedOcclusionBuffer::inverse_depth_at(int x, int y) const noexcept {
  const std::size_t t = static_cast<std::size_t>(y / tile_height) * static_cast<std::size_t>(tiles_x_) +
                        static_cast<std::size_t>(x / tile_width);
  const std::uint32_t* tile = tile_words(t);
  const float z0 = detail::masked_depth_word(tile, detail::masked_z0_word);
  const bool in_mask = ((tile[y % tile_height] >> (x % tile_width)) & 1u) != 0u;
  return in_mask ? std::max(z0, detail::masked_depth_word(tile, detail::masked_z1_word)) : z0;
}

bool MaskedOcclusionBuffer::rect_visible(const OcclusionRect& rect, float nearest) const noexcept {
  const int x0 = std::max(rect.x0, 0), y0 = std::max(rect.y0, 0);
  const int x1 = std::min(rect.x1, width_ - 1), y1 = std::min(rect.y1, height_ - 1);
  if (x0 > x1 || y0 > y1) return false;
  if (!(nearest > 0.0f)) return true;
  const float threshold = detail::occludee_threshold(nearest);
  for (int ty = y0 / tile_height; ty <= y1 / tile_height; ++ty) {
    for (int tx = x0 / tile_width; tx <= x1 / tile_width; ++tx) {
      const std::size_t t =
          static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles_x_) + static_cast<std::size_t>(tx);
      const std::uint32_t* tile = tile_words(t);
      if (detail::masked_depth_word(tile, detail::masked_z0_word) > threshold) continue;
      if (!(detail::masked_depth_word(tile, detail::masked_z1_word) > threshold)) return true;
      // Hidden only where the rectangle's pixels of this tile all lie in the mask.
      const int x_lo = tx * tile_width;
      const std::uint32_t need = detail::masked_span_bits(x0, x1, x_lo);
      const int r0 = std::max(y0 - ty * tile_height, 0),
                r1 = std::min(y1 - ty * tile_height, tile_height - 1);
      for (int r = r0; r <= r1; ++r) {
        if ((tile[r] & need) != need) return true;
      }
    }
  }
  return false;
}

bool MaskedOcclusionBuffer::box_visible(const glm::mat4& clip_from_world, const Aabb& box) const noexcept {
  const ProjectedBox pb = project_box(clip_from_world, box, near_, width_, height_);
  if (pb.crosses_near) return true;
  if (pb.offscreen) return false;
  return rect_visible(pb.rect, pb.nearest);
}

float MaskedOcclusionBuffer::depth_at(int x, int y) const noexcept {
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return inf;
  const float iw = inverse_depth_at(x, y);
  return iw > 0.0f ? 1.0f / iw : inf;
}

bool MaskedOcclusionBuffer::read_depth(std::span<float> out) const noexcept {
  return detail::read_depth_rows(*this, out);
}

std::size_t MaskedOcclusionBuffer::capacity_bytes() const noexcept {
  return storage_.capacity() * sizeof(std::uint32_t);
}

}  // namespace cullkit
