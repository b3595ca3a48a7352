// `cullkit render SCENE --out FILE.png`: what was culled and why, as a picture.
#include "cli_common.hpp"
#include "cli_tool_util.hpp"
#include "commands.hpp"
#include "cull_run.hpp"
#include "output_file.hpp"
#include "path_io.hpp"
#include "scene_source.hpp"
#include "view_camera.hpp"
#include "viz.hpp"

#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

namespace cullkit::cli {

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
  cmd->add_option("--out", o->out, "Output PNG")->required();
  cmd->add_option("--view", o->view, "camera, top or both")
      ->check(CLI::IsMember({"camera", "top", "both"}))
      ->capture_default_str();
  cmd->add_option("--overlay", o->overlay, "cells,frustum,portals,occluders,bounds | none")
      ->capture_default_str();
  cmd->add_option("--cell-depth", o->cell_depth, "Deepest structure level drawn by the cells overlay")
      ->check(CLI::Range(0u, 32u))
      ->capture_default_str();
  cmd->add_option("--stats", o->stats, "Also write the counters as JSON to this file");
  cmd->add_flag("--no-ghosts", o->no_ghosts, "Do not draw culled objects in x-ray");
  cmd->add_option("--samples", o->samples, "1 or 4 (anti-aliasing)")
      ->check(CLI::IsMember({1, 4}))
      ->capture_default_str();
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

      const Scene scene = open_scene_source(o->scene);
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
      if (!o->stats.empty()) {
        nlohmann::json j = stats_json(run->stats);
        j["scene"] = o->scene;
        j["out"] = o->out;
        j["size"] = {size.width, size.height};
        j["structure"] = to_string(config.structure);
        j["cull"] = stages_to_string(stages);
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
        j["render"] = {{"camera", raster(report.has_camera, report.camera_ms, report.camera)},
                       {"top", raster(report.has_top, report.top_ms, report.top)}};
        write_output_file(o->stats, j.dump(2) + "\n");
      }
      std::printf("wrote %s (%dx%d): %zu objects, %llu kept, cull %.3f ms, render %.1f ms\n", o->out.c_str(),
                  size.width, size.height, run->culler.object_count(),
                  static_cast<unsigned long long>(run->stats.objects_visible), run->stats.total_ms,
                  report.total_ms);
      return 0;
    });
  };
}

}  // namespace cullkit::cli
