// One scene flown with one structure (bench_flight.hpp).
#include "bench_flight.hpp"

#include "cull_run.hpp"
#include "output_file.hpp"
#include "path_io.hpp"
#include "render_cost.hpp"
#include "scene_player.hpp"
#include "viz.hpp"

#include <cullkit/culling/view.hpp>
#include <cullkit/oracle/visibility_oracle.hpp>
#include <cullkit/raster/renderer.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>

namespace cullkit::cli {
namespace {

// Triangles over every culling object (instances counted each time).
std::uint64_t object_triangles(const Scene& scene, const Culler& culler) {
  std::uint64_t n = 0;
  for (std::uint32_t i = 0; i < culler.object_count(); ++i) {
    const std::int32_t m = scene.graph.mesh(culler.object_node(i));
    if (m < 0) continue;
    for (const Primitive& p : scene.meshes[static_cast<std::size_t>(m)].primitives) n += p.triangle_count();
  }
  return n;
}

FrameRecord record_stats(const CullStats& s) {
  FrameRecord f{};
  f.frustum_ms = s.frustum.ms;
  f.portal_ms = s.portal.ms;
  f.backface_ms = s.backface.ms;
  f.occlusion_ms = s.occlusion.ms;
  f.total_ms = s.total_ms;
  f.kept = s.objects_visible;
  f.clusters_kept = s.clusters_visible;
  f.triangles_kept = s.triangles_visible;
  const StageCounters* c[4] = {&s.frustum, &s.portal, &s.backface, &s.occlusion};
  for (int q = 0; q < 4; ++q) {
    f.culled[q] = c[q]->objects_culled;
    f.clusters_culled[q] = c[q]->clusters_culled;
    f.triangles_culled[q] = c[q]->triangles_culled;
  }
  f.tightness = NAN;
  return f;
}

}  // namespace

RunRecord fly(const Scene& source, const std::string& label, std::size_t scene_index, CullStructure structure,
              const FrameCamera& camera, const FlightSettings& settings, Progress& progress) {
  CullerConfig config;
  config.stages = settings.stages;
  config.structure = structure;
  // An animated flight moves its own copy of the scene (each structure starts at frame 0).
  std::optional<Scene> moving;
  std::optional<ScenePlayer> player;
  if (settings.animate) {
    moving = source;
    player.emplace(source, settings.source);
    player->play(*moving, settings.animate->time(0));
  }
  const Scene& scene = moving ? *moving : source;
  auto run_ptr = std::make_unique<CullRun>(scene, config);  // std::invalid_argument: the caller decides
  const Aabb bounds = scene_bounds(scene);
  const ImageSize size = settings.size;
  std::unique_ptr<VisibilityOracle> oracle;
  std::unique_ptr<OcclusionMeter> meter;
  VisibilityImage image;
  if (settings.validate) {
    oracle = std::make_unique<VisibilityOracle>(scene, run_ptr->culler);
    meter = std::make_unique<OcclusionMeter>(scene, run_ptr->culler);
  }
  Renderer renderer(RendererOptions{1, 0});
  Framebuffer fb(size.width, size.height, true, true);
  std::optional<ClusterDrawList> clusters;  // follows the culler's cluster numbering
  clusters.emplace(scene, run_ptr->culler);
  RunRecord rec;
  rec.scene = label;
  rec.structure = to_string(structure);
  rec.build_ms = run_ptr->culler.build_ms();
  rec.objects = run_ptr->culler.object_count();
  rec.clusters = run_ptr->culler.cluster_count();
  rec.triangles = object_triangles(scene, run_ptr->culler);
  const auto fail = [&](int k, const std::string& why) {
    return std::runtime_error(label + ": " + rec.structure + ": frame " + std::to_string(k) + ": " + why);
  };
  for (int k = 0; k < settings.frames; ++k) {
    double update_ms = 0.0;
    if (moving && k > 0) {
      // Pose the frame; the culler follows through the object API (set_world() + update(), timed
      // as update_ms), or is rebuilt over the pose when meshes deform (the rebuild timed).
      player->play(*moving, settings.animate->time(static_cast<std::uint32_t>(k)));
      const auto t0 = std::chrono::steady_clock::now();
      if (player->deforms()) {
        run_ptr = std::make_unique<CullRun>(*moving, config);
      } else {
        (void)follow_scene(*moving, run_ptr->culler);
      }
      update_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (player->deforms()) clusters.emplace(scene, run_ptr->culler);
      if (oracle) {
        oracle->update(run_ptr->culler);
        meter = std::make_unique<OcclusionMeter>(scene, run_ptr->culler);
      }
    }
    CullRun& run = *run_ptr;
    const Camera cam = camera(k);
    if (const CullStatus st = run.cull(cam, size.width, size.height); st != CullStatus::ok) {
      throw fail(k, std::string("cull failed: ") + to_string(st));
    }
    FrameRecord f = record_stats(run.stats);
    f.update_ms = update_ms;
    if (moving) f.time = settings.animate->time(static_cast<std::uint32_t>(k));
    // The kept set and the whole scene drawn the same way: what culling saved the renderer.
    // The order alternates per frame so that neither draw always runs on the other's warm caches.
    f.raster_ms = f.raster_all_ms = NAN;
    if (settings.raster && k % 2 == 0) {
      f.raster_ms =
          timed_shaded_draw(renderer, fb, scene, run.culler, &*clusters, run.objects, run.clusters, cam);
      f.raster_all_ms = timed_shaded_draw(renderer, fb, scene, run.culler, nullptr, {}, {}, cam);
    } else if (settings.raster) {
      f.raster_all_ms = timed_shaded_draw(renderer, fb, scene, run.culler, nullptr, {}, {}, cam);
      f.raster_ms =
          timed_shaded_draw(renderer, fb, scene, run.culler, &*clusters, run.objects, run.clusters, cam);
    }
    if (oracle) {
      const View view =
          make_view(cam.view(), cam.projection(), size.width, size.height, cam.depth_convention());
      if (!oracle->render(view, image)) throw fail(k, "oracle refused the view");
      const CullOutputs outputs{run.objects, run.clusters};
      const VisibilityComparison cmp = oracle->compare(image, outputs);
      f.oracle_visible = cmp.oracle_visible;
      f.false_culls = cmp.false_culls;
      f.tightness = cmp.tightness();
      f.share = meter->measure(view, *oracle, image, outputs);
    }
    if (k == 0) rec.bytes = run.culler.structure_bytes();
    const bool picture = !settings.frames_out.empty() && k % settings.every == 0;
    if (picture || settings.on_frame) {
      VizFrame vf =
          run.viz_frame(scene, cam, bounds, label + "  " + rec.structure + "  frame " + std::to_string(k));
      if (settings.raster) {
        char line[160];
        std::snprintf(line, sizeof line, "render ms: kept %.2f  whole scene %.2f  (culling saved %.0f%%)",
                      f.raster_ms, f.raster_all_ms, 100.0 * RenderCost{f.raster_ms, f.raster_all_ms}.saved());
        vf.extra_lines.emplace_back(line);
      }
      if (settings.on_frame) settings.on_frame(vf, k);
      if (picture) {
        VizOptions vo;
        vo.width = size.width;
        vo.height = size.height;
        vo.samples = 1;
        char name[64];
        std::snprintf(name, sizeof name, "scene%02zu_%s_%05d.png", scene_index, rec.structure.c_str(), k);
        write_png_file(render_visualisation(vf, vo),
                       (std::filesystem::path(settings.frames_out) / name).string());
      }
    }
    rec.frames.push_back(f);
    progress.step(label + " " + rec.structure + " frame " + std::to_string(k + 1));
  }
  return rec;
}

}  // namespace cullkit::cli
