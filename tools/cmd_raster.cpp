// `cullkit raster`: depth-only fill rate of a clip-space triangle set (the exact DepthRasterizer,
// with --occlusion the conservative per-pixel OcclusionBuffer of occlusion culling, with --masked
// the conservative coverage-mask MaskedOcclusionBuffer), or per-pixel depth of a scene compared
// with Embree rays through the pixel centres.
#include <cullkit/oracle/raster_check.hpp>
#include "cli_common.hpp"
#include "commands.hpp"
#include "scene_source.hpp"

#include <cullkit/raster/depth_rasterizer.hpp>
#include <cullkit/raster/masked_occlusion_buffer.hpp>
#include <cullkit/raster/occlusion_buffer.hpp>
#include <cullkit/scene/scene_generators.hpp>

#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace cullkit::cli {
namespace {

struct RasterArgs {
  std::string input;
  std::string size{"1920x1080"};
  int threads{0};
  bool json{false};
  bool compare_embree{false};
  bool occlusion{false};
  bool masked{false};
  int views{4};
};

// Near plane of the --occlusion and --masked fills: the shared sets keep every w in [1, 10], so w = 0.5 clips
// nothing (the value the MOC comparison in bench/bench_moc_fill.cpp uses too).
constexpr float occlusion_fill_near = 0.5f;

// Reads N x 3 x (x, y, z, w) little-endian float32 (../shared/bench layout).
bool read_f32_triangles(const std::string& path, std::vector<glm::vec4>& out, std::string& error) {
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f) {
    error = "cannot open";
    return false;
  }
  const auto bytes = static_cast<std::uint64_t>(f.tellg());
  if (bytes == 0 || bytes % 48 != 0) {
    error =
        "size " + std::to_string(bytes) + " bytes is not a positive multiple of 48 (3 vertices x 4 floats)";
    return false;
  }
  if (bytes > (1ull << 32)) {
    error = "file larger than 4 GiB";
    return false;
  }
  out.resize(bytes / 16);
  f.seekg(0);
  f.read(reinterpret_cast<char*>(out.data()), std::streamsize(bytes));
  if (!f) {
    error = "read failed";
    return false;
  }
  return true;
}

int run_fill(const RasterArgs& a) {
  const ImageSize size = parse_size(a.size);
  std::vector<glm::vec4> clip;
  std::string error;
  if (!read_f32_triangles(a.input, clip, error)) {
    std::fprintf(stderr, "error: %s: %s\n", a.input.c_str(), error.c_str());
    return 1;
  }
  // The occlusion buffers draw on the calling thread only.
  const bool conservative = a.occlusion || a.masked;
  const int threads = conservative ? 1 : a.threads > 0 ? a.threads : tbb::this_task_arena::max_concurrency();
  std::vector<float> depth(std::size_t(size.width) * std::size_t(size.height));
  DepthRasterizer r;
  DepthRasterOptions o;
  o.cull = CullMode::none;
  o.threads = threads;
  OcclusionBuffer ob;
  MaskedOcclusionBuffer mb;
  if ((a.occlusion && ob.resize(size.width, size.height) != RasterStatus::ok) ||
      (a.masked && mb.resize(size.width, size.height) != RasterStatus::ok)) {
    std::fprintf(stderr, "error: --size: the occlusion buffers take 1..4096 pixels per side\n");
    return 2;
  }
  const auto draw = [&]() {
    if (a.masked) return mb.draw_clip(clip);
    if (a.occlusion) return ob.draw_clip(clip);
    return r.render(clip, depth, size.width, size.height, o);
  };
  std::vector<double> ms;
  for (int rep = 0; rep < 12; ++rep) {
    std::fill(depth.begin(), depth.end(), 1.0f);
    RasterStatus s = a.masked      ? mb.begin(occlusion_fill_near)
                     : a.occlusion ? ob.begin(occlusion_fill_near)
                                   : RasterStatus::ok;
    const auto t0 = std::chrono::steady_clock::now();
    if (s == RasterStatus::ok) s = draw();
    const auto t1 = std::chrono::steady_clock::now();
    if (s != RasterStatus::ok) {
      std::fprintf(stderr, "error: %s: %s\n", a.input.c_str(), to_string(s));
      return 1;
    }
    if (rep >= 2) ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());  // 2 warm-up
  }
  std::sort(ms.begin(), ms.end());
  const double median = 0.5 * (ms[ms.size() / 2] + ms[(ms.size() - 1) / 2]);
  const std::size_t tris = clip.size() / 3;
  const double mtris = double(tris) / (median * 1e-3) / 1e6;
  const char* rasterizer = a.masked ? "masked_buffer" : a.occlusion ? "occlusion_buffer" : "depth_rasterizer";
  const char* simd = to_string(a.masked      ? mb.simd()
                               : a.occlusion ? ob.simd()
                                             : depth_raster_simd_level(o.simd));
  // Pixels the last draw covered (a finite depth; the exact rasterizer's cleared value is 1).
  if (a.masked) (void)mb.read_depth(depth);
  if (a.occlusion) (void)ob.read_depth(depth);
  const float empty = conservative ? std::numeric_limits<float>::infinity() : 1.0f;
  const auto covered =
      static_cast<std::size_t>(std::count_if(depth.begin(), depth.end(), [&](float d) { return d < empty; }));
  if (a.json) {
    print_json({{"triangles", tris},
                {"size", std::to_string(size.width) + "x" + std::to_string(size.height)},
                {"rasterizer", rasterizer},
                {"simd", simd},
                {"threads", threads},
                {"median_ms", median},
                {"mtris_per_s", mtris},
                {"covered_pixels", covered}});
  } else {
    std::printf(
        "%zu triangles at %dx%d, %s (%s), %d thread(s): median %.3f ms over %zu runs, %.2f Mtris/s, %zu "
        "pixels "
        "covered\n",
        tris, size.width, size.height, rasterizer, simd, threads, median, ms.size(), mtris, covered);
  }
  return 0;
}

int run_compare(const RasterArgs& a) {
  const ImageSize size = parse_size(a.size);
  if (a.views < 1 || a.views > 1000) {
    std::fprintf(stderr, "error: --views must be in 1..1000\n");
    return 2;
  }
  const Scene scene = open_scene_source(a.input);
  if (scene.mesh_instances().empty()) {
    std::fprintf(stderr, "error: %s: scene has no mesh instances\n", a.input.c_str());
    return 1;
  }
  const EmbreeScene oracle = EmbreeScene::from_scene(scene);
  const auto c = compare_with_embree(scene, oracle, a.views, size.width, size.height);
  const bool pass = c.agree_fraction() >= 0.995 && c.disagree_off_silhouette == 0;
  if (a.json) {
    print_json({{"views", c.views},
                {"pixels", c.pixels},
                {"agree_fraction", c.agree_fraction()},
                {"disagree_off_silhouette", c.disagree_off_silhouette}});
  } else {
    std::printf("%llu views, %llu pixels: %.5f agree, %llu disagreeing off silhouettes: %s\n",
                static_cast<unsigned long long>(c.views), static_cast<unsigned long long>(c.pixels),
                c.agree_fraction(), static_cast<unsigned long long>(c.disagree_off_silhouette),
                pass ? "PASS" : "FAIL");
  }
  return c.agree_fraction() >= 0.995 ? 0 : 1;
}

}  // namespace

CommandRunner add_raster_command(CLI::App& root) {
  auto args = std::make_shared<RasterArgs>();
  CLI::App* cmd = root.add_subcommand(
      "raster",
      "Depth-only fill rate of a triangle set (FILE.f32), or a scene's depth vs Embree (--compare-embree)");
  cmd->add_option("input", args->input, "FILE.f32 (N x 3 x xyzw clip space) or a scene (glTF or gen:...)")
      ->required();
  cmd->add_option("--size", args->size, "Image size WxH (default 1920x1080; 256x192 for --compare-embree)");
  cmd->add_option("--threads", args->threads, "Threads for the fill (default: all)")
      ->check(CLI::Range(1, 1024));
  cmd->add_flag("--json", args->json, "Print JSON");
  cmd->add_flag("--compare-embree", args->compare_embree, "Compare every pixel's depth with an Embree ray");
  cmd->add_flag(
      "--occlusion", args->occlusion,
      "Fill the conservative occlusion buffer (occlusion culling's rasterizer, one thread) instead");
  cmd->add_flag("--masked", args->masked,
                "Fill the conservative coverage-mask buffer (MaskedOcclusionBuffer, one thread) instead")
      ->excludes("--occlusion");
  cmd->add_option("--views", args->views, "Seeded views for --compare-embree (default 4)");
  return [args, cmd] {
    try {
      if (args->compare_embree) {
        if (cmd->count("--size") == 0) args->size = "256x192";
        return run_compare(*args);
      }
      return run_fill(*args);
    } catch (const CLI::ValidationError& e) {  // a bad --size is a usage error
      std::fprintf(stderr, "error: %s\n", e.what());
      return 2;
    }
  };
}

}  // namespace cullkit::cli
