// `cullkit render SCENE --out FILE.png`: what was culled and why, as a picture;
// `cullkit render SCENE --path path.json --video FILE.webp`: the same along a camera path, as
// one animated WebP (flight_video.cpp).
#include "animate_spec.hpp"
#include "cli_common.hpp"
#include "cli_tool_util.hpp"
#include "commands.hpp"
#include "cull_run.hpp"
#include "flight_video.hpp"
#include "output_file.hpp"
#include "path_io.hpp"
#include "progress.hpp"
#include "render_cost.hpp"
#include "scene_source.hpp"
#include "view_camera.hpp"
#include "viz.hpp"

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

namespace cullkit::cli {
namespace {

// `--path --video`: culls and draws every frame of the path, encodes them as they come.
int render_path_video(const Scene& scene, const std::string& source, CullRun& run, const CullerConfig& config,
                      const CameraPathDesc& desc, int frames, const VizOptions& viz,
                      const std::string& video_file, const std::string& first_frame_png) {
  std::unique_ptr<CameraPath> path;
  try {
    path = std::make_unique<CameraPath>(desc);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "error: %s: bad camera path: %s\n", source.c_str(), e.what());
    return 1;
  }
  const Aabb bounds = scene_bounds(scene);
  const glm::ivec2 panel = camera_panel_size(viz);
  const float aspect = static_cast<float>(panel.x) / static_cast<float>(panel.y);
  FlightVideo video(viz, WebpAnimationOptions{}, video_file, frames, first_frame_png.empty() ? 0 : 1);
  Progress progress(static_cast<std::size_t>(frames));
  const std::string title = scene_label(source) + "  structure " + to_string(config.structure) + "  cull " +
                            stages_to_string(config.stages);
  std::uint64_t kept = 0;
  double cull_ms = 0.0;
  for (int k = 0; k < frames; ++k) {
    const CameraPose pose = path->pose_at_fraction(
        path->frame_fraction(static_cast<std::size_t>(k), static_cast<std::size_t>(frames)));
    const Camera cam =
        make_camera(CameraSpec{pose.eye, pose.target, pose.up, desc.fovy_degrees}, aspect, bounds);
    if (const CullStatus st = run.cull(cam, panel.x, panel.y); st != CullStatus::ok) {
      progress.line("error: " + source + ": frame " + std::to_string(k) + ": cull failed: " + to_string(st));
      return 1;
    }
    kept += run.stats.objects_visible;
    cull_ms += run.stats.total_ms;
    video.add(run.viz_frame(scene, cam, bounds,
                            title + "  frame " + std::to_string(k + 1) + "/" + std::to_string(frames)));
    progress.step("frame " + std::to_string(k + 1));
  }
  const std::string bytes = video.finish();
  write_output_file(video_file, bytes);
  if (!first_frame_png.empty() && !video.stills().empty()) {
    write_output_file(first_frame_png, video.stills().front().png);
  }
  std::printf(
      "wrote %s (%dx%d, %d frames, %zu KiB): %zu objects, %.1f kept and cull %.3f ms per frame on average; "
      "draw %.1f s, encode %.1f s\n",
      video_file.c_str(), viz.width, viz.height, frames, bytes.size() / 1024, run.culler.object_count(),
      static_cast<double>(kept) / frames, cull_ms / frames, video.draw_ms() / 1000.0,
      video.encode_ms() / 1000.0);
  return 0;
}

}  // namespace

CommandRunner add_render_command(CLI::App& root) {
  struct Options {
    std::string scene;
    std::string camera;
    std::string size{"1280x720"};
    std::string cull{"all"};
    std::string structure{"bvh"};
    std::string out;
    std::string view{"both"};
    std::string overlay{"cells,frustum,portals,occluders"};
    std::uint32_t cell_depth{5};
    std::string stats;
    bool no_ghosts{false};
    int samples{4};
    std::string path;
    std::string video;
    std::string frames{"120"};
    std::string time;  // glTF animation time in seconds ("" = the rest pose)
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = root.add_subcommand("render", "Render what the culler kept and culled (PNG)");
  cmd->add_option("scene", o->scene, "glTF file or gen:NAME:key=value,...")->required();
  cmd->add_option(
      "--camera", o->camera,
      "eye=X,Y,Z:target=X,Y,Z[:up=X,Y,Z][:fovy=DEG], gltf:N or a scene camera's name (default: frames the "
      "scene)");
  cmd->add_option("--size", o->size, "Image size WxH")->capture_default_str();
  cmd->add_option("--cull", o->cull, "Stages: frustum,backface,portal,occlusion | all | none")
      ->capture_default_str();
  cmd->add_option("--structure", o->structure, "flat, graph, octree, quadtree, kdtree, bsp or bvh")
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Output PNG (with --path: the first frame)");
  cmd->add_option("--view", o->view, "camera, top or both")
      ->check(CLI::IsMember({"camera", "top", "both"}))
      ->capture_default_str();
  cmd->add_option("--overlay", o->overlay, "cells,frustum,portals,occluders,bounds | none")
      ->capture_default_str();
  cmd->add_option("--cell-depth", o->cell_depth, "Deepest structure level drawn by the cells overlay")
      ->check(CLI::Range(0u, 32u))
      ->capture_default_str();
  cmd->add_option("--stats", o->stats, "Also write the counters as JSON to this file");
  cmd->add_option("--time", o->time, "Play the scene's glTF animations at T seconds before culling");
  cmd->add_flag("--no-ghosts", o->no_ghosts, "Do not draw culled objects in x-ray");
  cmd->add_option("--samples", o->samples, "1 or 4 (anti-aliasing)")
      ->check(CLI::IsMember({1, 4}))
      ->capture_default_str();
  CLI::Option* path_opt = cmd->add_option("--path", o->path, "Camera path JSON: fly it (needs --video)");
  CLI::Option* video_opt = cmd->add_option("--video", o->video, "Animated WebP of the --path flight");
  cmd->add_option("--frames", o->frames, "Frames along --path (1..100000)")->capture_default_str();
  path_opt->needs(video_opt);
  video_opt->needs(path_opt);
  return [o] {
    return run_with_usage_errors([&] {
      // Usage errors first (exit 2), before any work.
      const ImageSize size = parse_size(o->size);
      const CullStage stages = parse_stages(o->cull);
      CullerConfig config;
      config.stages = stages;
      config.structure = parse_structure_name(o->structure, "render");
      VizOptions viz;
      viz.width = size.width;
      viz.height = size.height;
      viz.view = o->view == "camera" ? ViewMode::camera : (o->view == "top" ? ViewMode::top : ViewMode::both);
      viz.overlays = parse_overlays(o->overlay);
      viz.overlays.ghosts = !o->no_ghosts;
      viz.overlays.cell_depth = o->cell_depth;
      viz.samples = o->samples;
      const CameraChoice choice = parse_camera_choice(o->camera);
      if (o->out.empty() && o->video.empty()) throw CLI::ValidationError("--out", "give --out FILE.png");
      const int frames = static_cast<int>(parse_whole(o->frames, "--frames", 1, 100000));
      if (!o->path.empty() && choice.kind != CameraChoice::Kind::default_view) {
        throw CLI::ValidationError("--camera", "give --camera or --path, not both");
      }
      if (!o->path.empty() && !o->stats.empty()) {
        throw CLI::ValidationError("--stats", "--stats reports one camera; not with --path");
      }
      std::optional<CameraPathDesc> path;
      if (!o->path.empty()) {
        try {
          path = read_path_file(o->path);
        } catch (const PathFileError& e) {
          std::fprintf(stderr, "error: %s\n", e.what());
          return 1;
        }
      }
      const bool timed = !o->time.empty();
      const double time = timed ? parse_float(o->time, "--time", "T") : 0.0;

      Scene scene = open_scene_source(o->scene);
      if (timed) play_scene_at(scene, time);  // std::runtime_error: exit 1 with the message
      const Aabb bounds = scene_bounds(scene);
      const glm::ivec2 panel = camera_panel_size(viz);
      const ViewCamera view = resolve_camera(choice, framing_camera(bounds), o->scene, scene, bounds,
                                             static_cast<float>(panel.x) / static_cast<float>(panel.y));
      std::unique_ptr<CullRun> run;
      try {
        run = std::make_unique<CullRun>(scene, config);
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "error: %s: %s\n", o->scene.c_str(), e.what());
        return 1;
      }
      if (path) return render_path_video(scene, o->scene, *run, config, *path, frames, viz, o->video, o->out);
      const CullStatus status = run->cull(view.camera, panel.x, panel.y);
      if (status != CullStatus::ok) {
        std::fprintf(stderr, "error: %s: cull failed: %s\n", o->scene.c_str(), to_string(status));
        return 1;
      }
      const VizFrame frame =
          run->viz_frame(scene, view.camera, bounds,
                         scene_label(o->scene) + "  structure " + to_string(config.structure) + "  cull " +
                             stages_to_string(stages));
      VizReport report;
      const Framebuffer image = render_visualisation(frame, viz, &report);
      write_png_file(image, o->out);  // OutputError: main() prints "error: FILE: reason", exit 1
      std::string saved_text;
      if (!o->stats.empty()) {
        // What culling saved: the kept set against every object, drawn the same way at the
        // camera panel's size and samples (medians of three).
        const RenderCost cost = measure_render_cost(scene, run->culler, run->objects, run->clusters,
                                                    view.camera, panel.x, panel.y, o->samples);
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      "; shaded draw %.2f ms kept, %.2f ms whole scene (culling saved %.0f%%)", cost.kept_ms,
                      cost.all_ms, 100.0 * cost.saved());
        saved_text = buf;
        nlohmann::json j = stats_json(run->stats);
        j["scene"] = o->scene;
        j["out"] = o->out;
        j["size"] = {size.width, size.height};
        j["structure"] = to_string(config.structure);
        j["cull"] = stages_to_string(stages);
        j["time"] = timed ? nlohmann::json(time) : nlohmann::json(nullptr);
        j["objects"] = run->culler.object_count();
        j["clusters"] = run->culler.cluster_count();
        j["build_ms"] = run->culler.build_ms();
        const CameraSpec& p = view.pose;
        j["camera"] = {
            {"eye", {p.eye.x, p.eye.y, p.eye.z}},
            {"target", {p.target.x, p.target.y, p.target.z}},
            {"up", {p.up.x, p.up.y, p.up.z}},
            {"fovy_deg", p.fovy_degrees},
            {"near", view.camera.near_distance()},
            {"far", std::isfinite(view.camera.far_distance()) ? nlohmann::json(view.camera.far_distance())
                                                              : nlohmann::json(nullptr)},
            {"source", view.label}};
        j["render_ms"] = report.total_ms;
        auto raster = [](bool drawn, double ms, const RenderStats& r) {
          if (!drawn) return nlohmann::json(nullptr);
          return nlohmann::json{{"ms", ms},
                                {"triangles", r.triangles},
                                {"triangles_culled", r.culled},
                                {"triangles_drawn", r.drawn},
                                {"lines", r.lines}};
        };
        j["render_kept_ms"] = cost.kept_ms;
        j["render_all_ms"] = cost.all_ms;
        j["render_saved"] =
            std::isfinite(cost.saved()) ? nlohmann::json(cost.saved()) : nlohmann::json(nullptr);
        j["render"] = {{"camera", raster(report.has_camera, report.camera_ms, report.camera)},
                       {"top", raster(report.has_top, report.top_ms, report.top)}};
        write_output_file(o->stats, j.dump(2) + "\n");
      }
      std::printf("wrote %s (%dx%d): %zu objects, %llu kept, cull %.3f ms, render %.1f ms%s\n",
                  o->out.c_str(), size.width, size.height, run->culler.object_count(),
                  static_cast<unsigned long long>(run->stats.objects_visible), run->stats.total_ms,
                  report.total_ms, saved_text.c_str());
      return 0;
    });
  };
}

}  // namespace cullkit::cli
