// `cullkit demo [--out demo.png]`: the README's main job. Generates a city (or opens --scene),
// culls it from a camera inside the scene with every stage, prints scene and per-stage
// statistics, and writes the visualisation PNG.
#include "cli_common.hpp"
#include "cli_tool_util.hpp"
#include "commands.hpp"
#include "cull_run.hpp"
#include "output_file.hpp"
#include "path_io.hpp"
#include "scene_source.hpp"
#include "view_camera.hpp"
#include "viz.hpp"

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

namespace cullkit::cli {

CommandRunner add_demo_command(CLI::App& root) {
  struct Options {
    std::string scene{"gen:city:n=10000,seed=1"};
    std::string out;
    std::string size{"1280x720"};
    std::string cull{"all"};
    std::string structure{"bvh"};
    std::string camera;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd =
      root.add_subcommand("demo", "Generate a city, cull it from a default camera, print statistics");
  cmd->add_option("--scene", o->scene, "Scene (glTF file or gen:NAME:key=value,...)")->capture_default_str();
  cmd->add_option("--out", o->out, "Visualisation PNG to write");
  cmd->add_option("--size", o->size, "Image size WxH")->capture_default_str();
  cmd->add_option("--cull", o->cull, "Stages: frustum,backface,portal,occlusion | all")
      ->capture_default_str();
  cmd->add_option("--structure", o->structure, "flat, graph, octree, quadtree, kdtree, bsp or bvh")
      ->capture_default_str();
  cmd->add_option("--camera", o->camera,
                  "gltf:N, a scene camera's name, or eye=X,Y,Z:target=X,Y,Z[:up=X,Y,Z][:fovy=DEG] "
                  "(default: inside the scene)");
  return [o] {
    return run_with_usage_errors([&] {
      const ImageSize size = parse_size(o->size);
      const CullStage stages = parse_stages(o->cull);
      CullerConfig config;
      config.stages = stages;
      config.structure = parse_structure_name(o->structure, "demo");
      const CameraChoice choice = parse_camera_choice(o->camera);

      const auto t0 = std::chrono::steady_clock::now();
      const Scene scene = open_scene_source(o->scene);
      const double gen_ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      const SceneStats st = compute_stats(scene);
      std::printf("scene %s (%.1f ms)\n", o->scene.c_str(), gen_ms);
      std::printf(
          "  nodes %zu, mesh instances %zu, meshes %zu, triangles %zu (%zu unique), graph depth %zu\n",
          st.nodes, st.mesh_nodes, st.meshes, st.scene_triangles, st.mesh_triangles, scene.graph.depth());
      std::printf("  bounds [%.1f %.1f %.1f] - [%.1f %.1f %.1f], cells %zu, portals %zu\n", st.bounds.min.x,
                  st.bounds.min.y, st.bounds.min.z, st.bounds.max.x, st.bounds.max.y, st.bounds.max.z,
                  scene.cells.size(), scene.portals.size());

      VizOptions viz;
      viz.width = size.width;
      viz.height = size.height;
      viz.overlays.occluders = true;  // the demo culls with occlusion: show what occluded
      const glm::ivec2 panel = camera_panel_size(viz);
      const Aabb bounds = scene_bounds(scene);
      const ViewCamera view = resolve_camera(choice, inside_camera(scene, bounds), o->scene, scene, bounds,
                                             static_cast<float>(panel.x) / static_cast<float>(panel.y));
      const CameraSpec& spec = view.pose;
      const Camera& camera = view.camera;
      CullRun run(scene, config);
      // Two frames: the first warms the context (allocation, coherency); the second is reported.
      for (int k = 0; k < 2; ++k) {
        if (const CullStatus s = run.cull(camera, panel.x, panel.y); s != CullStatus::ok) {
          std::fprintf(stderr, "error: cull failed: %s\n", to_string(s));
          return 1;
        }
      }
      const CullStats& s = run.stats;
      std::printf("camera eye (%.1f, %.1f, %.1f) -> target (%.1f, %.1f, %.1f), fovy %.0f, %dx%d\n",
                  spec.eye.x, spec.eye.y, spec.eye.z, spec.target.x, spec.target.y, spec.target.z,
                  spec.fovy_degrees, panel.x, panel.y);
      std::printf("culler: structure %s, stages %s, %zu objects, %zu clusters, built in %.1f ms\n",
                  to_string(config.structure), stages_to_string(stages).c_str(), run.culler.object_count(),
                  run.culler.cluster_count(), run.culler.build_ms());
      std::printf("  %-10s %9s %9s %9s %12s %9s\n", "stage", "tested", "culled", "clusters", "tris culled",
                  "ms");
      const std::pair<const char*, const StageCounters*> rows[] = {{"frustum", &s.frustum},
                                                                   {"portal", &s.portal},
                                                                   {"backface", &s.backface},
                                                                   {"occlusion", &s.occlusion}};
      for (const auto& [name, c] : rows) {
        std::printf("  %-10s %9llu %9llu %9llu %12llu %9.3f\n", name,
                    static_cast<unsigned long long>(c->objects_tested),
                    static_cast<unsigned long long>(c->objects_culled),
                    static_cast<unsigned long long>(c->clusters_culled),
                    static_cast<unsigned long long>(c->triangles_culled), c->ms);
      }
      std::printf("  kept %llu of %zu objects (%.1f%%), %llu triangles; cull %.3f ms; %llu occluders drawn\n",
                  static_cast<unsigned long long>(s.objects_visible), run.culler.object_count(),
                  100.0 * static_cast<double>(s.objects_visible) /
                      static_cast<double>(std::max<std::size_t>(1, run.culler.object_count())),
                  static_cast<unsigned long long>(s.triangles_visible), s.total_ms,
                  static_cast<unsigned long long>(s.occluders_drawn));
      if (o->out.empty()) return 0;
      const VizFrame frame = run.viz_frame(
          scene, camera, bounds,
          "cullkit demo: " + scene_label(o->scene) + "  structure " + to_string(config.structure));
      const auto t1 = std::chrono::steady_clock::now();
      const Framebuffer image = render_visualisation(frame, viz);
      write_png_file(image, o->out);  // OutputError: main() prints "error: FILE: reason", exit 1
      std::printf("wrote %s (%dx%d, rendered in %.0f ms)\n", o->out.c_str(), size.width, size.height,
                  std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count());
      return 0;
    });
  };
}

}  // namespace cullkit::cli
