// `cullkit bench SCENE... --csv F --md F --plot F.png --video F.webp --html F.html`: flies each
// scene along its camera path (or holds one --camera) with each structure and records per-frame
// culling (and raster) cost and effect. The flight is bench_flight.cpp; the CSV, Markdown, plot
// and HTML writers are bench_csv.cpp, bench_markdown.cpp, bench_plot.cpp and bench_html.cpp, the
// animation flight_video.cpp.
#include "bench_flight.hpp"
#include "bench_report.hpp"
#include "cli_common.hpp"
#include "cli_tool_util.hpp"
#include "commands.hpp"
#include "flight_video.hpp"
#include "output_file.hpp"
#include "path_io.hpp"
#include "progress.hpp"
#include "scene_source.hpp"
#include "view_camera.hpp"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace cullkit::cli {
namespace {

// The camera of each frame for one scene: the held --camera, or the --path (or the scene's
// default path) sampled at even arc length.
FrameCamera scene_frame_camera(const CameraChoice& choice, const std::optional<CameraPathDesc>& given_path,
                               const std::string& source, const Scene& scene, const Aabb& bounds, int frames,
                               float aspect) {
  if (choice.kind != CameraChoice::Kind::default_view) {
    const Camera fixed = resolve_camera(choice, CameraSpec{}, source, scene, bounds, aspect).camera;
    return [fixed](int) { return fixed; };
  }
  auto path = std::make_shared<CameraPath>(given_path ? *given_path : default_path(scene));
  const auto n = static_cast<std::size_t>(frames);
  return [path, n, aspect, bounds](int k) {
    const CameraPose pose = path->pose_at_fraction(path->frame_fraction(static_cast<std::size_t>(k), n));
    return make_camera(CameraSpec{pose.eye, pose.target, pose.up, path->desc().fovy_degrees}, aspect, bounds);
  };
}

}  // namespace

CommandRunner add_bench_command(CLI::App& root) {
  struct Options {
    std::vector<std::string> scenes;
    std::string path;
    std::string camera;
    std::string frames{"120"};
    std::string structure{"all"};
    std::string cull{"frustum,occlusion"};
    std::string size{"640x360"};
    bool validate{false};
    bool no_raster{false};
    std::string csv;
    std::string md;
    std::string plot;
    std::string frames_out;
    std::string every{"10"};
    std::string video;
    std::string html;
    std::string animate;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd =
      root.add_subcommand("bench", "Fly scenes along camera paths and benchmark culling per structure");
  cmd->add_option("scenes", o->scenes, "glTF files or gen:NAME:key=value,... specs")->required();
  cmd->add_option("--path", o->path, "Camera path JSON (default: `cullkit path`'s default per scene)");
  cmd->add_option(
      "--camera", o->camera,
      "Hold one camera for every frame: gltf:N, a scene camera's name, or eye=X,Y,Z:target=X,Y,Z");
  cmd->add_option("--frames", o->frames, "Frames per scene and structure (1..1000000)")
      ->capture_default_str();
  cmd->add_option("--structure", o->structure,
                  "all or a comma list (flat, graph, octree, quadtree, kdtree, bsp, bvh)")
      ->capture_default_str();
  cmd->add_option("--cull", o->cull, "Stages: frustum,backface,portal,occlusion | all | none")
      ->capture_default_str();
  cmd->add_option("--size", o->size, "Viewport WxH")->capture_default_str();
  cmd->add_flag("--validate", o->validate, "Compare every frame with the Embree visibility oracle");
  cmd->add_flag("--no-raster", o->no_raster, "Skip rasterising the kept set (raster_ms empty)");
  cmd->add_option("--csv", o->csv, "Per-frame CSV output");
  cmd->add_option("--md", o->md, "Markdown summary output (also printed on stdout)");
  cmd->add_option("--plot", o->plot, "PNG plot of per-frame cull time and culled fraction");
  cmd->add_option("--frames-out", o->frames_out, "Directory for every K-th frame's visualisation PNG");
  cmd->add_option(
      "--animate", o->animate,
      "Play the scenes' glTF animations (or a generated scene's motion, gen:...,moving=F): frame k at "
      "START + k (END - START) / (STEPS - 1) "
      "seconds, STEPS frames (START:END:STEPS; replaces --frames)");
  cmd->add_option("--every", o->every, "K for --frames-out (1..1000000)")->capture_default_str();
  cmd->add_option("--video", o->video,
                  "Animated WebP of the first structure's flights: camera and bird's-eye views, counters");
  cmd->add_option("--html", o->html, "Self-contained HTML report: table, plots, frames and the animation");
  return [o, cmd] {
    return run_with_usage_errors([&] {
      FlightSettings settings;
      settings.size = parse_size(o->size);
      settings.stages = parse_stages(o->cull);
      settings.frames = static_cast<int>(parse_whole(o->frames, "--frames", 1, 1000000));
      settings.every = static_cast<int>(parse_whole(o->every, "--every", 1, 1000000));
      settings.validate = o->validate;
      settings.raster = !o->no_raster;
      settings.frames_out = o->frames_out;
      if (!o->animate.empty()) {
        if (cmd->count("--frames") > 0) {
          throw CLI::ValidationError("--animate", "gives the frame count (STEPS): --frames does not apply");
        }
        settings.animate = parse_animate_spec(o->animate);
        settings.frames = static_cast<int>(settings.animate->steps);
      }
      const std::vector<CullStructure> structures = parse_structures(o->structure);
      const CameraChoice choice = parse_camera_choice(o->camera);
      if (choice.kind != CameraChoice::Kind::default_view && !o->path.empty()) {
        throw CLI::ValidationError("--camera", "give --camera or --path, not both");
      }
      std::optional<CameraPathDesc> given_path;
      if (!o->path.empty()) {
        try {
          given_path = read_path_file(o->path);
        } catch (const PathFileError& e) {
          std::fprintf(stderr, "error: %s\n", e.what());
          return 1;
        }
      }
      if (!o->frames_out.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(o->frames_out, ec);
        if (ec) {
          std::fprintf(stderr, "error: %s: cannot create directory (%s)\n", o->frames_out.c_str(),
                       ec.message().c_str());
          return 1;
        }
      }
      const ImageSize size = settings.size;
      const float aspect = static_cast<float>(size.width) / static_cast<float>(size.height);
      std::vector<RunRecord> runs;
      // The animation (--video, and for --html) follows the first structure through every scene;
      // its camera panel is the flight's viewport, the bird's-eye view beside it.
      std::unique_ptr<FlightVideo> video;
      if (!o->video.empty() || !o->html.empty()) {
        video = std::make_unique<FlightVideo>(video_viz_options(size.width, size.height),
                                              WebpAnimationOptions{}, o->video.empty() ? o->html : o->video,
                                              static_cast<int>(o->scenes.size()) * settings.frames, 4);
      }
      Progress progress(o->scenes.size() * structures.size() * static_cast<std::size_t>(settings.frames));
      for (std::size_t si = 0; si < o->scenes.size(); ++si) {
        const std::string& source = o->scenes[si];
        const Scene scene = open_scene_source(source);
        const Aabb bounds = scene_bounds(scene);
        const std::string label = scene_label(source);
        const FrameCamera frame_camera =
            scene_frame_camera(choice, given_path, source, scene, bounds, settings.frames, aspect);
        bool video_done = false;
        for (CullStructure structure : structures) {
          FlightSettings run_settings = settings;
          run_settings.source = source;
          if (video && !video_done) {
            run_settings.on_frame = [&video](const VizFrame& f, int) { video->add(f); };
          }
          try {
            runs.push_back(fly(scene, label, si, structure, frame_camera, run_settings, progress));
            video_done = video_done || static_cast<bool>(run_settings.on_frame);
          } catch (const std::invalid_argument& e) {
            if (o->structure != "all") {
              progress.line(std::string("error: ") + source + ": " + to_string(structure) + ": " + e.what());
              return 1;
            }
            // `all` means every structure this build offers: skip the missing ones, say so.
            progress.line(std::string("note: ") + source + ": skipping " + to_string(structure) + ": " +
                          e.what());
            progress.skip(static_cast<std::size_t>(settings.frames));
          } catch (const std::runtime_error& e) {
            progress.line(std::string("error: ") + e.what());
            return 1;
          }
        }
        if (!progress.terminal()) {
          progress.line("bench: " + label + ": " + std::to_string(structures.size()) + " structures x " +
                        std::to_string(settings.frames) + " frames done (scene " + std::to_string(si + 1) +
                        " of " + std::to_string(o->scenes.size()) + ")");
        }
      }

      if (!o->csv.empty()) write_output_file(o->csv, bench_csv(runs, o->validate));
      const std::string md = bench_markdown(runs, o->validate);
      std::printf("%s", md.c_str());
      std::string video_bytes;
      if (video && video->frames() > 0) {
        video_bytes = video->finish();
        if (!o->video.empty()) write_output_file(o->video, video_bytes);
        char line[256];
        std::snprintf(line, sizeof line,
                      "bench: animation %dx%d, %d frames, %zu KiB (draw %.1f s, encode %.1f s)",
                      video->width(), video->height(), video->frames(), video_bytes.size() / 1024,
                      video->draw_ms() / 1000.0, video->encode_ms() / 1000.0);
        progress.line(line);
      }
      std::ostringstream preface;
      preface << "Culling per frame (ms) along each scene's camera path: " << settings.frames << " frames at "
              << size.width << "x" << size.height << ", stages " << stages_to_string(settings.stages)
              << ". Culled fractions are per object, triangle and cluster over all frames; occlusion shares"
              << " (with --validate) are occlusion-culled / hidden frustum survivors (frustum survivors the"
              << " Embree oracle does not see), pooled over all frames. Render ms: the kept set and the"
              << " whole scene drawn the same way (flat-shaded, 1 sample).";
      if (!o->md.empty()) write_output_file(o->md, preface.str() + "\n\n" + md);
      const std::string plot_title = "cullkit bench: " + stages_to_string(settings.stages);
      if (!o->plot.empty()) {
        write_png_file(bench_plot(runs, o->scenes.size() > 1, o->validate, plot_title), o->plot);
      }
      if (!o->html.empty()) {
        BenchHtmlMedia media;
        media.plot_png = encode_png(bench_plot(runs, o->scenes.size() > 1, o->validate, plot_title), o->html);
        media.video_webp = video_bytes;
        if (video) {
          media.video_width = video->width();
          media.video_height = video->height();
          media.stills = video->stills();
          media.video_caption = (runs.empty() ? std::string() : runs.front().structure) + ", " +
                                std::to_string(video->frames()) + " frames over " +
                                std::to_string(o->scenes.size()) + " scene(s), 25 frames per second";
        }
        write_output_file(o->html, bench_html("cullkit bench report", preface.str(), md, media));
      }
      const std::uint64_t false_culls = bench_false_culls(runs);
      if (o->validate && false_culls > 0) {
        std::fprintf(stderr, "error: %llu false culls (objects visible to the oracle but culled)\n",
                     static_cast<unsigned long long>(false_culls));
        return 1;
      }
      return 0;
    });
  };
}

}  // namespace cullkit::cli
