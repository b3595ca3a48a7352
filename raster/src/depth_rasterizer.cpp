// Depth-only rasterizer pipeline: validate, clip, snap, cull, set up, bin (per chunk, in
// parallel), then rasterise tiles in parallel in submission order (see depth_rasterizer.hpp).
#include <cullkit/raster/depth_rasterizer.hpp>
#include <cullkit/scene/cpu_features.hpp>

#include "raster_front_end.hpp"
#include "thread_arena.hpp"
#include "triangle_setup.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>
#include <vector>

namespace cullkit {

SimdLevel resolve_simd_level(SimdLevel requested) noexcept {
  const bool avx512 = cpu_has_avx512();
  const bool avx2 = cpu_has_avx2();
  const bool sse41 = cpu_has_sse41();
  const SimdLevel below_avx2 = sse41 ? SimdLevel::sse41 : SimdLevel::scalar;
  switch (requested) {
    case SimdLevel::scalar:
      return SimdLevel::scalar;
    case SimdLevel::sse41:
      return below_avx2;
    case SimdLevel::avx2:
      return avx2 ? SimdLevel::avx2 : below_avx2;
    case SimdLevel::avx512:
    case SimdLevel::best:
      return avx512 ? SimdLevel::avx512 : (avx2 ? SimdLevel::avx2 : below_avx2);
  }
  return SimdLevel::scalar;
}

SimdLevel depth_raster_simd_level(SimdLevel requested) noexcept {
  const SimdLevel level = resolve_simd_level(requested);
  return level == SimdLevel::avx512 ? SimdLevel::avx2 : level;
}

namespace {

using detail::tile_shift;
using detail::tile_size;
constexpr std::size_t chunk_triangles = 2048;  // fixed: bins never depend on the thread count

struct Chunk {
  std::vector<detail::DepthTri> tris;
  std::vector<std::uint32_t> offsets;  // per tile, into ids (size tiles + 1)
  std::vector<std::uint32_t> cursor;
  std::vector<detail::DepthTri> binned;  // copies in tile-major order: tiles read sequentially
  DepthRasterStats stats;
};

bool finite4(const glm::vec4& v) noexcept {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && std::isfinite(v.w);
}

}  // namespace

struct DepthRasterizer::Impl {
  DepthRasterOptions options;
  std::span<float> depth;
  std::uint32_t* counts{nullptr};
  int width{0}, height{0}, tiles_x{0}, tiles_y{0};
  bool in_frame{false};
  detail::ClipPlanes planes;
  detail::DepthTileKernel kernel{&detail::depth_tile_scalar};
  std::vector<std::unique_ptr<Chunk>> chunks;
  std::size_t used{0};
  DepthRasterStats stats;
  detail::ThreadArena arena;

  template <class F>
  void run(F&& f) {
    arena.run(options.threads, std::forward<F>(f));
  }

  void emit(Chunk& c, const glm::vec4& a, const glm::vec4& b, const glm::vec4& d) {
    const glm::vec4* v[3] = {&a, &b, &d};
    detail::FixedVertex f[3];
    for (int i = 0; i < 3; ++i) {
      detail::ScreenPoint s;
      if (!detail::to_screen(&v[i]->x, width, height, options.y_down, s)) {
        ++c.stats.culled;
        return;
      }
      f[i].x = detail::round_to_fixed(s.x);
      f[i].y = detail::round_to_fixed(s.y);
      f[i].z = float(double(v[i]->z) * s.inv_w);
    }
    const std::int64_t area2 = (f[1].x - f[0].x) * (f[2].y - f[0].y) - (f[1].y - f[0].y) * (f[2].x - f[0].x);
    if (area2 == 0) {
      ++c.stats.culled;
      return;
    }
    // Pixel y runs down when y_down, which mirrors the orientation seen in NDC.
    const bool front = options.y_down ? area2 < 0 : area2 > 0;
    if ((options.cull == CullMode::back && !front) || (options.cull == CullMode::front && front)) {
      ++c.stats.culled;
      return;
    }
    if (area2 < 0) std::swap(f[1], f[2]);
    detail::DepthTri t;
    if (!detail::setup_depth_triangle(f[0], f[1], f[2], width, height, t)) {
      ++c.stats.culled;
      return;
    }
    ++c.stats.drawn;
    c.tris.push_back(t);
  }

  void process(Chunk& c, std::span<const glm::vec4> clip, std::span<const std::uint32_t> indices,
               std::size_t first, std::size_t count) {
    c.tris.clear();
    c.stats = {};
    for (std::size_t t = first; t < first + count; ++t) {
      glm::vec4 v[3];
      for (int k = 0; k < 3; ++k) v[k] = indices.empty() ? clip[3 * t + k] : clip[indices[3 * t + k]];
      ++c.stats.triangles;
      // Trivial reject against the real view volume (screen sides, near, far).
      const float* const corners[3] = {&v[0].x, &v[1].x, &v[2].x};
      const detail::TriangleClipTest test = detail::test_triangle(planes, corners);
      if (test.reject) {
        ++c.stats.culled;
        continue;
      }
      const std::uint32_t any = test.clip;
      if (any == 0) {
        emit(c, v[0], v[1], v[2]);
        continue;
      }
      ++c.stats.clipped;
      std::array<std::array<float, 4>, detail::max_clip_vertices> poly, tmp;
      for (int k = 0; k < 3; ++k) poly[k] = {v[k].x, v[k].y, v[k].z, v[k].w};
      const int n = detail::clip_polygon<4>(poly, 3, tmp, planes, any);
      if (n < 3) {
        ++c.stats.culled;
        continue;
      }
      const glm::vec4 p0(poly[0][0], poly[0][1], poly[0][2], poly[0][3]);
      for (int i = 1; i + 1 < n; ++i) {
        emit(c, p0, glm::vec4(poly[i][0], poly[i][1], poly[i][2], poly[i][3]),
             glm::vec4(poly[i + 1][0], poly[i + 1][1], poly[i + 1][2], poly[i + 1][3]));
      }
    }
    // Bin: counting sort of (tile, triangle) pairs.
    const std::size_t tiles = std::size_t(tiles_x) * std::size_t(tiles_y);
    c.offsets.assign(tiles + 1, 0);
    for (const auto& t : c.tris) {
      for (int ty = t.y0 >> tile_shift; ty <= (t.y1 >> tile_shift); ++ty)
        for (int tx = t.x0 >> tile_shift; tx <= (t.x1 >> tile_shift); ++tx)
          ++c.offsets[std::size_t(ty) * tiles_x + tx + 1];
    }
    for (std::size_t i = 0; i < tiles; ++i) c.offsets[i + 1] += c.offsets[i];
    if (c.binned.size() < c.offsets[tiles]) c.binned.resize(c.offsets[tiles]);  // grow only: no re-zeroing
    c.cursor.assign(c.offsets.begin(), c.offsets.end() - 1);
    for (std::uint32_t id = 0; id < c.tris.size(); ++id) {
      const auto& t = c.tris[id];
      for (int ty = t.y0 >> tile_shift; ty <= (t.y1 >> tile_shift); ++ty)
        for (int tx = t.x0 >> tile_shift; tx <= (t.x1 >> tile_shift); ++tx)
          c.binned[c.cursor[std::size_t(ty) * tiles_x + tx]++] = t;
    }
  }

  RasterStatus add(std::span<const glm::vec4> clip, std::span<const std::uint32_t> indices) {
    if (!in_frame) return RasterStatus::not_in_frame;
    if (indices.empty() && clip.size() % 3 != 0) return RasterStatus::bad_index;
    if (!indices.empty() && indices.size() % 3 != 0) return RasterStatus::bad_index;
    for (const auto i : indices)
      if (i >= clip.size()) return RasterStatus::bad_index;
    for (const auto& v : clip)
      if (!finite4(v)) return RasterStatus::non_finite_input;
    const std::size_t tri_count = indices.empty() ? clip.size() / 3 : indices.size() / 3;
    const std::size_t new_chunks = (tri_count + chunk_triangles - 1) / chunk_triangles;
    const std::size_t base = used;
    while (chunks.size() < used + new_chunks) chunks.push_back(std::make_unique<Chunk>());
    used += new_chunks;
    auto body = [&](std::size_t k) {
      const std::size_t first = k * chunk_triangles;
      process(*chunks[base + k], clip, indices, first, std::min(chunk_triangles, tri_count - first));
    };
    run([&](bool parallel) {
      if (parallel) {
        tbb::parallel_for(std::size_t(0), new_chunks, body);
      } else {
        for (std::size_t k = 0; k < new_chunks; ++k) body(k);
      }
    });
    for (std::size_t k = base; k < used; ++k) {
      const auto& s = chunks[k]->stats;
      stats.triangles += s.triangles, stats.culled += s.culled, stats.clipped += s.clipped,
          stats.drawn += s.drawn;
    }
    return RasterStatus::ok;
  }

  void render_tile(std::size_t tile) {
    const int tx = int(tile % std::size_t(tiles_x)), ty = int(tile / std::size_t(tiles_x));
    const detail::PixelRect rect{tx * tile_size, ty * tile_size, std::min(width, (tx + 1) * tile_size),
                                 std::min(height, (ty + 1) * tile_size)};
    for (std::size_t k = 0; k < used; ++k) {
      const Chunk& c = *chunks[k];
      for (std::uint32_t i = c.offsets[tile]; i < c.offsets[tile + 1]; ++i) {
        kernel(c.binned[i], rect, depth.data(), width, options.compare, counts);
      }
    }
  }

  RasterStatus end() {
    if (!in_frame) return RasterStatus::not_in_frame;
    in_frame = false;
    const std::size_t tiles = std::size_t(tiles_x) * std::size_t(tiles_y);
    run([&](bool parallel) {
      if (parallel) {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, tiles, 1),
                          [&](const tbb::blocked_range<std::size_t>& r) {
                            for (std::size_t t = r.begin(); t != r.end(); ++t) render_tile(t);
                          });
      } else {
        for (std::size_t t = 0; t < tiles; ++t) render_tile(t);
      }
    });
    return RasterStatus::ok;
  }

  RasterStatus begin(std::size_t pixels, int w, int h, const DepthRasterOptions& o) {
    in_frame = false;
    if (w < 1 || h < 1 || w > max_image_side || h > max_image_side || o.threads < 0)
      return RasterStatus::bad_argument;
    if (pixels != std::size_t(w) * std::size_t(h)) return RasterStatus::size_mismatch;
    options = o;
    width = w, height = h;
    tiles_x = detail::tile_count(w);
    tiles_y = detail::tile_count(h);
    planes = detail::make_viewport_clip_planes(ndc_z_min(o.depth), w, h);
    switch (depth_raster_simd_level(o.simd)) {
      case SimdLevel::avx2:
        kernel = &detail::depth_tile_avx2;
        break;
      case SimdLevel::sse41:
        kernel = &detail::depth_tile_sse41;
        break;
      default:
        kernel = &detail::depth_tile_scalar;
        break;
    }
    used = 0;
    stats = {};
    in_frame = true;
    return RasterStatus::ok;
  }
};

DepthRasterizer::DepthRasterizer() : impl_(std::make_unique<Impl>()) {}
DepthRasterizer::~DepthRasterizer() = default;
DepthRasterizer::DepthRasterizer(DepthRasterizer&&) noexcept = default;
DepthRasterizer& DepthRasterizer::operator=(DepthRasterizer&&) noexcept = default;

RasterStatus DepthRasterizer::begin(std::span<float> depth, int width, int height,
                                    const DepthRasterOptions& options) {
  const RasterStatus s = impl_->begin(depth.size(), width, height, options);
  impl_->depth = depth;
  impl_->counts = nullptr;
  return s;
}

RasterStatus DepthRasterizer::add(std::span<const glm::vec4> clip) {
  return impl_->add(clip, {});
}

RasterStatus DepthRasterizer::add(std::span<const glm::vec4> clip, std::span<const std::uint32_t> indices) {
  if (indices.empty()) return impl_->in_frame ? RasterStatus::ok : RasterStatus::not_in_frame;
  return impl_->add(clip, indices);
}

RasterStatus DepthRasterizer::end() {
  return impl_->end();
}

RasterStatus DepthRasterizer::render(std::span<const glm::vec4> clip, std::span<float> depth, int width,
                                     int height, const DepthRasterOptions& options) {
  RasterStatus s = begin(depth, width, height, options);
  if (s != RasterStatus::ok) return s;
  s = add(clip);
  if (s != RasterStatus::ok) {
    impl_->in_frame = false;
    return s;
  }
  return end();
}

RasterStatus DepthRasterizer::count_coverage(std::span<const glm::vec4> clip, std::span<std::uint32_t> counts,
                                             int width, int height, const DepthRasterOptions& options) {
  RasterStatus s = impl_->begin(counts.size(), width, height, options);
  if (s != RasterStatus::ok) return s;
  impl_->depth = {};
  impl_->counts = counts.data();
  s = impl_->add(clip, {});
  if (s != RasterStatus::ok) {
    impl_->in_frame = false;
    return s;
  }
  s = impl_->end();
  impl_->counts = nullptr;
  return s;
}

const DepthRasterStats& DepthRasterizer::stats() const noexcept {
  return impl_->stats;
}

RasterStatus transform_to_clip(std::span<const glm::vec3> points, const glm::mat4& m,
                               std::span<glm::vec4> out) noexcept {
  if (points.size() != out.size()) return RasterStatus::size_mismatch;
  for (std::size_t i = 0; i < points.size(); ++i) out[i] = m * glm::vec4(points[i], 1.0f);
  return RasterStatus::ok;
}

}  // namespace cullkit
