// Depth-only fill rate side by side with Intel's Masked Occlusion Culling (docs/peers.md): the
// three shared triangle sets (../shared/bench) at 512x256 and 1920x1080, single thread, drawn by
// MOC AVX2 (RenderTriangles, BACKFACE_NONE), cullkit's DepthRasterizer (threads = 1) and
// cullkit's conservative buffers (draw_clip): the per-pixel OcclusionBuffer and the coverage-mask
// MaskedOcclusionBuffer. All of them read the same loaded vertices in
// the same process, so their ratios are meaningful even on a noisy machine. Only the draw is
// timed: each buffer is cleared with the timer paused (the clears differ in size: a float per
// pixel for DepthRasterizer, a few bits and two depths per pixel group for MOC). Time is the
// benchmark thread's CPU time (Google Benchmark's default): every rasterizer here runs on that
// one thread, so it equals wall time when the machine is idle and, unlike wall time, does not
// count the slices other processes take on a shared machine.
// Names: BM_MocFill/SET/WxH/RASTERIZER; counter Mtri (a rate: Mtri/s).
// Run: bin/cullkit_bench --benchmark_filter=MocFill (or Fill, with BM_DepthFill).
#include <cullkit/raster/depth_rasterizer.hpp>
#include <cullkit/raster/masked_occlusion_buffer.hpp>
#include <cullkit/raster/occlusion_buffer.hpp>

#include <benchmark/benchmark.h>

#include "bench_peers.hpp"
#include "bench_triangle_sets.hpp"

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <string>
#include <vector>

namespace cullkit {
namespace {

// Every vertex of the sets has w in [1, 10] (../shared/bench/README.md): a near plane at
// w = 0.5 clips nothing, so no rasterizer pays for clipping and none skips a triangle.
constexpr float fill_near_w = 0.5f;

enum class FillRasterizer { moc_avx2, depth_rasterizer, occlusion_buffer, masked_buffer };

const char* to_string(FillRasterizer r) {
  switch (r) {
    case FillRasterizer::moc_avx2:
      return "moc_avx2";
    case FillRasterizer::depth_rasterizer:
      return "depth_rasterizer";
    case FillRasterizer::occlusion_buffer:
      return "occlusion_buffer";
    case FillRasterizer::masked_buffer:
      return "masked_buffer";
  }
  return "?";
}

void report_rate(benchmark::State& state, std::size_t triangles) {
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(triangles));
  // Iteration-invariant rate: millions of triangles per draw / seconds per draw = Mtri/s.
  state.counters["Mtri"] =
      benchmark::Counter(double(triangles) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
}

void fill_depth_rasterizer(benchmark::State& state, const std::vector<glm::vec4>& tris, int w, int h) {
  std::vector<float> depth(std::size_t(w) * std::size_t(h));
  DepthRasterizer r;
  DepthRasterOptions o;
  o.threads = 1;
  for (auto _ : state) {
    state.PauseTiming();
    std::fill(depth.begin(), depth.end(), 1.0f);
    state.ResumeTiming();
    if (r.render(tris, depth, w, h, o) != RasterStatus::ok) {
      state.SkipWithError("DepthRasterizer::render failed");
      return;
    }
    benchmark::DoNotOptimize(depth.data());
  }
  state.SetLabel("threads=1");
}

// OcclusionBuffer or MaskedOcclusionBuffer: the same calls.
template <class Buffer>
void fill_occlusion_buffer(benchmark::State& state, const std::vector<glm::vec4>& tris, int w, int h) {
  Buffer ob;
  if (ob.resize(w, h) != RasterStatus::ok) {
    state.SkipWithError("resize failed");
    return;
  }
  for (auto _ : state) {
    state.PauseTiming();
    const RasterStatus begun = ob.begin(fill_near_w);
    state.ResumeTiming();
    if (begun != RasterStatus::ok || ob.draw_clip(tris) != RasterStatus::ok) {
      state.SkipWithError("draw_clip failed");
      return;
    }
    benchmark::ClobberMemory();
  }
  state.SetLabel(std::string("simd=") + to_string(ob.simd()));
}

void fill_moc(benchmark::State& state, const std::vector<glm::vec4>& tris, int w, int h) {
#if defined(CULLKIT_HAVE_MOC)
  // The sets are unindexed: triangle t is vertices 3t, 3t + 1, 3t + 2.
  std::vector<unsigned int> indices(tris.size());
  std::iota(indices.begin(), indices.end(), 0u);
  bench::MocPtr moc = bench::make_moc_avx2();
  moc->SetResolution(unsigned(w), unsigned(h));
  moc->SetNearClipPlane(fill_near_w);
  const int n = int(tris.size() / 3);
  for (auto _ : state) {
    state.PauseTiming();
    moc->ClearBuffer();
    state.ResumeTiming();
    // Default layout: float4 (x, y, z, w) clip space, stride 16; both windings drawn.
    moc->RenderTriangles(&tris[0].x, indices.data(), n, nullptr, MaskedOcclusionCulling::BACKFACE_NONE);
    benchmark::ClobberMemory();
  }
  state.SetLabel(bench::moc_implementation_name(*moc));
#else
  (void)tris, (void)w, (void)h;
  state.SkipWithError(bench::moc_absent_message);
#endif
}

void BM_MocFill(benchmark::State& state, int set, int size, FillRasterizer rasterizer) {
  const auto* tris = bench::load_triangle_set(set);
  if (tris == nullptr) {
    state.SkipWithError((std::string("shared triangle set absent: ") + bench::triangle_sets[set] +
                         " (set CULLKIT_DATA or place it at ../shared/bench)")
                            .c_str());
    return;
  }
  const int w = bench::fill_sizes[size][0], h = bench::fill_sizes[size][1];
  switch (rasterizer) {
    case FillRasterizer::moc_avx2:
      fill_moc(state, *tris, w, h);
      break;
    case FillRasterizer::depth_rasterizer:
      fill_depth_rasterizer(state, *tris, w, h);
      break;
    case FillRasterizer::occlusion_buffer:
      fill_occlusion_buffer<OcclusionBuffer>(state, *tris, w, h);
      break;
    case FillRasterizer::masked_buffer:
      fill_occlusion_buffer<MaskedOcclusionBuffer>(state, *tris, w, h);
      break;
  }
  report_rate(state, tris->size() / 3);
}

// Grouped by set and size so the rasterizers of one input sit next to each other in the output.
const bool registered = [] {
  for (int set = 0; set < bench::triangle_set_count; ++set) {
    std::string stem = bench::triangle_sets[set];
    stem = stem.substr(0, stem.find('.'));
    for (int size : {1, 0}) {
      for (FillRasterizer r : {FillRasterizer::moc_avx2, FillRasterizer::depth_rasterizer,
                               FillRasterizer::occlusion_buffer, FillRasterizer::masked_buffer}) {
        const std::string name = "BM_MocFill/" + stem + "/" + std::to_string(bench::fill_sizes[size][0]) +
                                 "x" + std::to_string(bench::fill_sizes[size][1]) + "/" + to_string(r);
        benchmark::RegisterBenchmark(name.c_str(), BM_MocFill, set, size, r)->Unit(benchmark::kMillisecond);
      }
    }
  }
  return true;
}();

}  // namespace
}  // namespace cullkit
