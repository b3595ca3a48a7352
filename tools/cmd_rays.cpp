// `cullkit rays SCENE --structure kdtree|bsp|bvh --count N --seed S [--threads T] [--batch MODE] [--json]`:
// builds the index over the scene's flattened triangles, casts the seeded ray mix of
// ray_check.hpp through it and through Embree (both single-threaded, closest hit) and compares
// every hit. Our rays are cast twice: as one batch (closest_triangle_hits: the ray layout's
// interleaved batch query on a large layout; mrays_per_s) and one ray at a time
// (single_ray_mrays_per_s); Embree's rate is rtcIntersect1 per ray (embree_mrays_per_s), and its
// ray-stream API rtcIntersect1M is timed too (embree_stream_mrays_per_s). Exit 1 when any ray
// mismatches (edge ties, where the ray passes within input rounding of a triangle boundary, are
// reported, not failures: see compare_hits) or the batch differs from the single rays.
#include "cli_common.hpp"
#include "cli_tool_util.hpp"
#include "commands.hpp"
#include "scene_source.hpp"

#include <cullkit/oracle/embree_scene.hpp>
#include <cullkit/oracle/oracle_range.hpp>
#include <cullkit/oracle/ray_check.hpp>
#include <cullkit/spatial/bsp.hpp>
#include <cullkit/spatial/bvh.hpp>
#include <cullkit/spatial/kd_tree.hpp>
#include <cullkit/spatial/triangle_rays.hpp>

#include <tbb/global_control.h>

#include <sys/resource.h>

#include <algorithm>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

namespace cullkit::cli {

namespace {

struct RaysOptions {
  std::string scene;
  std::string structure{"bvh"};
  std::string count_text{"100000"};  // strict whole numbers (cli_parse.hpp), parsed by the runner
  std::string seed_text{"1"};
  std::size_t count{100000};
  std::uint64_t seed{1};
  int threads{0};
  std::string batch{"auto"};  // RayBatchMode of the batch: auto, sequential or interleaved
  bool json{false};
};

RayBatchMode batch_mode(const std::string& name) {
  if (name == "sequential") return RayBatchMode::sequential;
  if (name == "interleaved") return RayBatchMode::interleaved;
  return RayBatchMode::automatic;
}

double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

struct Traced {
  std::vector<RayHit> hits;          // the batch's
  double ms{0.0};                    // the batch
  double single_ms{0.0};             // the same rays one at a time
  std::size_t batch_differences{0};  // rays whose batch answer differs from the single-ray one
  bool interleaved{false};           // the batch ran interleaved
  IndexStats stats;
  double build_ms{0.0};
  double prepare_ms{0.0};         // ray layout (RayBvh, RayKdTree or gathered triangles), part of build_ms
  std::size_t prepared_bytes{0};  // its memory
};

template <class Index, class Build>
Traced run_index(Build&& build, const TriangleMeshView& mesh, const std::vector<Ray>& rays, int threads,
                 RayBatchMode mode) {
  Traced out;
  const auto t0 = std::chrono::steady_clock::now();
  Index index = [&] {
    if (threads > 0) {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                static_cast<std::size_t>(threads));
      return build();
    }
    return build();
  }();
  // Part of the build: the 4-wide RayBvh for the BVH, the RayKdTree for the KD-tree, gathered
  // triangles for the BSP.
  const auto t_prepare = std::chrono::steady_clock::now();
  const auto triangles = prepare_triangles(index, mesh);
  out.prepare_ms = ms_since(t_prepare);
  if constexpr (RayLayout<std::remove_cvref_t<decltype(triangles)>>) {
    out.prepared_bytes = triangles.memory_bytes();
  } else {
    out.prepared_bytes = triangles.size() * sizeof(triangles[0]);
  }
  out.build_ms = ms_since(t0);
  out.stats = index.stats();
  out.hits.resize(rays.size());
  std::vector<RayHit> single(rays.size());
  const auto t1 = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < rays.size(); ++i) single[i] = closest_triangle_hit(index, triangles, rays[i]);
  out.single_ms = ms_since(t1);
  const auto t2 = std::chrono::steady_clock::now();
  (void)closest_triangle_hits(index, triangles, rays, out.hits, mode);  // sizes match by construction
  out.ms = ms_since(t2);
  for (std::size_t i = 0; i < rays.size(); ++i) {
    out.batch_differences += single[i].id != out.hits[i].id || single[i].t != out.hits[i].t ? 1 : 0;
  }
  if constexpr (RayLayout<std::remove_cvref_t<decltype(triangles)>>) {
    out.interleaved = batch_interleaves(mode, triangles.memory_bytes());
  }
  return out;
}

// Bytes each ray holds while the command runs: the ray, our batch and single-ray hits, and
// Embree's single and stream hits.
constexpr std::size_t kBytesPerRay = sizeof(Ray) + 2 * sizeof(RayHit) + 2 * sizeof(OracleHit);

// Memory this process can use: the kernel's MemAvailable, capped by the address-space limit
// (ulimit -v); 0 when neither is known.
std::uint64_t available_memory_bytes() {
  std::uint64_t have = 0;
  std::ifstream in("/proc/meminfo");
  std::string key;
  std::uint64_t kib = 0;
  std::string unit;
  while (in >> key >> kib >> unit) {
    if (key == "MemAvailable:") {
      have = kib * 1024;
      break;
    }
  }
  struct rlimit limit {};
  if (::getrlimit(RLIMIT_AS, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY) {
    const auto as = static_cast<std::uint64_t>(limit.rlim_cur);
    have = have == 0 ? as : std::min(have, as);
  }
  return have;
}

int run_rays(const RaysOptions& o) {
  // Refuse a count whose rays and hits alone cannot fit before loading or building anything.
  const std::uint64_t need = static_cast<std::uint64_t>(o.count) * kBytesPerRay;
  const std::uint64_t have = available_memory_bytes();
  if (have > 0 && need > have / 2) {
    std::fprintf(
        stderr,
        "error: --count: %zu rays need %.2f GiB for rays and hits (%zu bytes each), more than half of "
        "the %.2f GiB available (MemAvailable, ulimit -v); at most %llu rays here\n",
        o.count, static_cast<double>(need) / 1073741824.0, kBytesPerRay,
        static_cast<double>(have) / 1073741824.0, static_cast<unsigned long long>(have / 2 / kBytesPerRay));
    return 2;
  }
  const Scene scene = open_scene_source(o.scene);
  const EmbreeScene oracle = [&] {
    if (o.threads > 0) {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                static_cast<std::size_t>(o.threads));
      return EmbreeScene::from_scene(scene);
    }
    return EmbreeScene::from_scene(scene);
  }();
  const TriangleMeshView mesh{oracle.positions(), oracle.indices()};
  const std::vector<Ray> rays = make_ray_mix(mesh.positions, mesh.indices, o.count, o.seed);
  require_oracle_rays(rays, "cullkit rays");  // an untraceable ray would miss in Embree: no vacuous pass
  Traced ours;
  const RayBatchMode mode = batch_mode(o.batch);
  if (o.structure == "bvh") {
    ours = run_index<Bvh>([&] { return Bvh::build(mesh); }, mesh, rays, o.threads, mode);
  } else if (o.structure == "kdtree") {
    ours = run_index<KdTree>([&] { return KdTree::build(mesh, KdTreeConfig::for_rays()); }, mesh, rays,
                             o.threads, mode);
  } else {
    ours = run_index<Bsp>([&] { return Bsp::build(mesh); }, mesh, rays, o.threads, mode);
  }
  std::vector<OracleHit> reference(rays.size());
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < rays.size(); ++i) reference[i] = oracle.intersect(rays[i]);
  const double embree_ms = ms_since(t0);
  std::vector<OracleHit> streamed(rays.size());
  const auto t_stream = std::chrono::steady_clock::now();
  oracle.intersect_stream(rays, streamed);
  const double embree_stream_ms = ms_since(t_stream);
  std::size_t mismatches = 0;
  std::size_t ties = 0;
  std::size_t hits = 0;
  long first_mismatch = -1;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    hits += reference[i].hit() ? 1 : 0;
    const HitAgreement a =
        compare_hits(rays[i], reference[i], ours.hits[i].id, ours.hits[i].t, mesh.positions, mesh.indices);
    if (a == HitAgreement::edge_tie) ++ties;
    if (a == HitAgreement::mismatch) {
      if (first_mismatch < 0) first_mismatch = static_cast<long>(i);
      ++mismatches;
    }
  }
  const auto rate = [&](double ms) {
    return ms > 0.0 ? static_cast<double>(rays.size()) / (ms * 1000.0) : 0.0;
  };
  if (o.json) {
    nlohmann::json j;
    j["scene"] = o.scene;
    j["structure"] = o.structure;
    j["triangles"] = oracle.triangle_count();
    j["rays"] = rays.size();
    j["hits"] = hits;
    j["mismatches"] = mismatches;
    j["edge_ties"] = ties;
    j["build_ms"] = ours.build_ms;
    j["embree_build_ms"] = oracle.build_ms();
    j["mrays_per_s"] = rate(ours.ms);
    j["single_ray_mrays_per_s"] = rate(ours.single_ms);
    j["batch"] = ours.interleaved ? "interleaved" : "sequential";
    j["batch_differences"] = ours.batch_differences;
    j["embree_mrays_per_s"] = rate(embree_ms);
    j["embree_stream_mrays_per_s"] = rate(embree_stream_ms);
    j["nodes"] = ours.stats.nodes;
    j["max_depth"] = ours.stats.max_depth;
    j["references_per_primitive"] = ours.stats.references_per_primitive;
    j["sah_cost"] = ours.stats.sah_cost;
    j["ray_layout_ms"] = ours.prepare_ms;
    j["ray_layout_bytes"] = ours.prepared_bytes;
    print_json(j);
  } else {
    std::printf("%s over %zu triangles: %zu rays, %zu hits, %zu mismatches, %zu edge ties\n",
                o.structure.c_str(), oracle.triangle_count(), rays.size(), hits, mismatches, ties);
    std::printf("build %.2f ms (Embree %.2f ms)\n", ours.build_ms, oracle.build_ms());
    std::printf(
        "%.2f Mrays/s as one batch (%s), %.2f Mrays/s one ray at a time (Embree: %.2f Mrays/s "
        "rtcIntersect1, %.2f Mrays/s rtcIntersect1M)\n",
        rate(ours.ms), ours.interleaved ? "interleaved" : "sequential", rate(ours.single_ms), rate(embree_ms),
        rate(embree_stream_ms));
  }
  if (ours.batch_differences > 0) {
    std::fprintf(stderr, "error: %zu of %zu rays differ between the batch and single-ray queries\n",
                 ours.batch_differences, rays.size());
    return 1;
  }
  if (mismatches > 0) {
    const auto i = static_cast<std::size_t>(first_mismatch);
    std::fprintf(
        stderr,
        "error: %zu of %zu rays differ from Embree; first: ray %zu origin (%g, %g, %g) direction (%g, %g, "
        "%g): ours triangle %u t %g, Embree triangle %u t %g\n",
        mismatches, rays.size(), i, rays[i].origin.x, rays[i].origin.y, rays[i].origin.z, rays[i].direction.x,
        rays[i].direction.y, rays[i].direction.z, ours.hits[i].id, ours.hits[i].t, reference[i].triangle,
        reference[i].t);
    return 1;
  }
  return 0;
}

}  // namespace

CommandRunner add_rays_command(CLI::App& root) {
  auto opts = std::make_shared<RaysOptions>();
  CLI::App* sub =
      root.add_subcommand("rays", "Cast seeded random rays through a spatial index and Embree; compare hits");
  sub->add_option("scene", opts->scene, "glTF file or generator spec (gen:city:n=1000,...)")->required();
  sub->add_option("--structure", opts->structure, "Index: kdtree, bsp or bvh")
      ->check(CLI::IsMember({"kdtree", "bsp", "bvh"}));
  sub->add_option("--count", opts->count_text,
                  "Number of rays (1..100000000, and rays and hits must fit in "
                  "half the available memory)");
  sub->add_option("--seed", opts->seed_text, "Ray seed (0..2^64-1)");
  sub->add_option("--threads", opts->threads, "Build threads (0 = all)")->check(CLI::Range(0, 1024));
  sub->add_option("--batch", opts->batch,
                  "Batch scheduling of our rays: auto (interleaved on layouts from 16 MiB), sequential or "
                  "interleaved (results are identical)")
      ->check(CLI::IsMember({"auto", "sequential", "interleaved"}));
  sub->add_flag("--json", opts->json, "JSON output");
  return [opts] {
    return run_with_usage_errors([&] {
      opts->count = static_cast<std::size_t>(parse_whole(opts->count_text, "--count", 1, 100000000));
      opts->seed = parse_whole(opts->seed_text, "--seed", 0, std::numeric_limits<std::uint64_t>::max());
      return run_rays(*opts);
    });
  };
}

}  // namespace cullkit::cli
