// `cullkit bench SCENE... --csv F --md F --plot F.png`: flies each scene along its camera path
// with each structure and records per-frame culling (and raster) cost and effect.
#include "canvas.hpp"
#include "cli_common.hpp"
#include "cli_tool_util.hpp"
#include "commands.hpp"
#include "cull_run.hpp"
#include "path_io.hpp"
#include "plot.hpp"
#include "scene_source.hpp"
#include "viz.hpp"

#include <cullkit/oracle/occlusion_meter.hpp>
#include <cullkit/oracle/visibility_oracle.hpp>
#include <cullkit/raster/renderer.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace cullkit::cli {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

struct FrameRecord {
  double frustum_ms, portal_ms, backface_ms, occlusion_ms, total_ms, raster_ms;
  std::uint64_t kept, clusters_kept, triangles_kept;
  std::uint64_t culled[4];  // frustum, portal, backface, occlusion (objects + clusters)
  std::uint64_t oracle_visible, false_culls;
  double tightness;
  OcclusionAccounting share;  // --validate: frustum/hidden survivors and occlusion culls
};

struct RunRecord {
  std::string scene;
  std::string structure;
  double build_ms{0.0};
  std::size_t bytes{0};
  std::size_t objects{0};
  std::size_t clusters{0};
  std::vector<FrameRecord> frames;
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

void progress(std::size_t done, std::size_t total, const std::string& what) {
  // Redraw only when the percentage moves (long runs would otherwise flood a logged stderr).
  static int last = -1;
  const int percent = total == 0 ? 100 : static_cast<int>(100 * done / total);
  if (percent == last && done != total) return;
  last = percent;
  const int width = 30;
  const int fill = total == 0 ? width : static_cast<int>(width * done / total);
  std::fprintf(stderr, "\r[%.*s%*s] %3d%% %-48.48s", fill, "==============================", width - fill, "",
               total == 0 ? 100 : static_cast<int>(100 * done / total), what.c_str());
  if (done == total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

// Draws the kept set shaded (1 sample) and returns the wall time: the raster cost culling buys.
double raster_kept(Renderer& r, Framebuffer& fb, const Scene& scene, const CullRun& run, const Camera& cam) {
  const auto t0 = Clock::now();
  fb.clear_color(glm::vec4(0.0f, 0.0f, 0.0f, 1.0f));
  fb.clear_depth(far_depth(cam.depth_convention()));
  std::array<Light, 1> light{};
  light[0].kind = Light::Kind::directional;
  light[0].direction = glm::normalize(glm::vec3(-0.4f, -1.0f, -0.3f));
  Lighting lighting;
  lighting.lights = light;
  if (r.begin(fb, cam, lighting) != RasterStatus::ok) return NAN;
  for (std::uint32_t i = 0; i < run.culler.object_count(); ++i) {
    if (run.objects[i] != CullReason::visible) continue;
    const NodeId node = run.culler.object_node(i);
    const std::int32_t m = scene.graph.mesh(node);
    if (m < 0) continue;
    DrawOptions d;
    d.model = scene.graph.world(node);
    d.cull = CullMode::back;
    d.shading = ShadingModel::flat;
    for (const Primitive& p : scene.meshes[static_cast<std::size_t>(m)].primitives) {
      d.material.diffuse = glm::vec3(p.base_color);
      d.cull = p.double_sided ? CullMode::none : CullMode::back;
      (void)r.draw(MeshView{p.positions, p.normals, p.indices}, d);
    }
  }
  (void)r.end();
  return ms_since(t0);
}

// Pooled occlusion share of a run, "55.3% (31469/56909)" (culled / hidden), or "n/a".
std::string share_cell(const std::vector<FrameRecord>& frames, bool clusters, bool validate) {
  OcclusionShare sum;
  for (const FrameRecord& f : frames) sum += clusters ? f.share.clusters : f.share.objects;
  if (!validate || sum.hidden_survivors == 0) return "n/a";
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.1f%% (%llu/%llu)", 100.0 * sum.share(),
                static_cast<unsigned long long>(sum.occlusion_culled),
                static_cast<unsigned long long>(sum.hidden_survivors));
  return buf;
}

// The CSV's occlusion-share columns after `tightness` (empty without --validate or when nothing
// was hidden).
std::string share_csv(const OcclusionAccounting& a, bool validate) {
  if (!validate) return ",,,,,,,";
  auto share = [](const OcclusionShare& s) {
    return s.hidden_survivors == 0 ? std::string() : std::to_string(s.share());
  };
  return "," + std::to_string(a.objects.frustum_survivors) + "," +
         std::to_string(a.objects.hidden_survivors) + "," + share(a.objects) + "," +
         std::to_string(a.clusters.frustum_survivors) + "," + std::to_string(a.clusters.hidden_survivors) +
         "," + std::to_string(a.clusters.occlusion_culled) + "," + share(a.clusters);
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace

CommandRunner add_bench_command(CLI::App& root) {
  struct Options {
    std::vector<std::string> scenes;
    std::string path;
    int frames{120};
    std::string structure{"all"};
    std::string cull{"frustum,occlusion"};
    std::string size{"640x360"};
    bool validate{false};
    bool no_raster{false};
    std::string csv;
    std::string md;
    std::string plot;
    std::string frames_out;
    int every{10};
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd =
      root.add_subcommand("bench", "Fly scenes along camera paths and benchmark culling per structure");
  cmd->add_option("scenes", o->scenes, "glTF files or gen:NAME:key=value,... specs")->required();
  cmd->add_option("--path", o->path, "Camera path JSON (default: `cullkit path`'s default per scene)");
  cmd->add_option("--frames", o->frames, "Frames per scene and structure")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmd->add_option("--structure", o->structure,
                  "all or a comma list (flat, graph, octree, quadtree, kdtree, bsp, bvh)")
      ->capture_default_str();
  cmd->add_option("--cull", o->cull, "Stages: frustum,backface,portal,occlusion | all")
      ->capture_default_str();
  cmd->add_option("--size", o->size, "Viewport WxH")->capture_default_str();
  cmd->add_flag("--validate", o->validate, "Compare every frame with the Embree visibility oracle");
  cmd->add_flag("--no-raster", o->no_raster, "Skip rasterising the kept set (raster_ms empty)");
  cmd->add_option("--csv", o->csv, "Per-frame CSV output");
  cmd->add_option("--md", o->md, "Markdown summary output (also printed on stdout)");
  cmd->add_option("--plot", o->plot, "PNG plot of per-frame cull time and culled fraction");
  cmd->add_option("--frames-out", o->frames_out, "Directory for every K-th frame's visualisation PNG");
  cmd->add_option("--every", o->every, "K for --frames-out")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  return [o] {
    return run_with_usage_errors([&] {
      const ImageSize size = parse_size(o->size);
      const CullStage stages = parse_stages(o->cull);
      const std::vector<CullStructure> structures = parse_structures(o->structure);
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
      std::vector<RunRecord> runs;
      const std::size_t total = o->scenes.size() * structures.size() * static_cast<std::size_t>(o->frames);
      std::size_t done = 0;
      for (std::size_t si = 0; si < o->scenes.size(); ++si) {
        const std::string& source = o->scenes[si];
        const Scene scene = open_scene_source(source);
        const Aabb bounds = scene_bounds(scene);
        const CameraPath path(given_path ? *given_path : default_path(scene));
        const float aspect = static_cast<float>(size.width) / static_cast<float>(size.height);
        for (CullStructure structure : structures) {
          CullerConfig config;
          config.stages = stages;
          config.structure = structure;
          std::unique_ptr<CullRun> run;
          try {
            run = std::make_unique<CullRun>(scene, config);
          } catch (const std::invalid_argument& e) {
            if (o->structure == "all") {
              // `all` means every structure this build offers: skip the missing ones, say so.
              std::fprintf(stderr, "\nnote: %s: skipping %s: %s\n", source.c_str(), to_string(structure),
                           e.what());
              done += static_cast<std::size_t>(o->frames);
              continue;
            }
            std::fprintf(stderr, "\nerror: %s: %s: %s\n", source.c_str(), to_string(structure), e.what());
            return 1;
          }
          std::unique_ptr<VisibilityOracle> oracle;
          VisibilityImage image;
          std::unique_ptr<OcclusionMeter> meter;
          if (o->validate) oracle = std::make_unique<VisibilityOracle>(scene, run->culler);
          if (o->validate) meter = std::make_unique<OcclusionMeter>(scene, run->culler);
          Renderer renderer(RendererOptions{1, 0});
          Framebuffer fb(size.width, size.height, true, true);
          RunRecord rec;
          rec.scene = scene_label(source);
          rec.structure = to_string(structure);
          rec.build_ms = run->culler.build_ms();
          rec.objects = run->culler.object_count();
          rec.clusters = run->culler.cluster_count();
          for (int k = 0; k < o->frames; ++k) {
            const CameraPose pose = path.pose_at_fraction(
                path.frame_fraction(static_cast<std::size_t>(k), static_cast<std::size_t>(o->frames)));
            CameraSpec spec{pose.eye, pose.target, pose.up, path.desc().fovy_degrees};
            const Camera cam = make_camera(spec, aspect, bounds);
            if (const CullStatus st = run->cull(cam, size.width, size.height); st != CullStatus::ok) {
              std::fprintf(stderr, "\nerror: %s: frame %d: cull failed: %s\n", source.c_str(), k,
                           to_string(st));
              return 1;
            }
            const CullStats& s = run->stats;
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
            for (int q = 0; q < 4; ++q) f.culled[q] = c[q]->objects_culled;
            f.raster_ms = o->no_raster ? NAN : raster_kept(renderer, fb, scene, *run, cam);
            f.tightness = NAN;
            if (oracle) {
              const View view =
                  make_view(cam.view(), cam.projection(), size.width, size.height, cam.depth_convention());
              if (!oracle->render(view, image)) {
                std::fprintf(stderr, "\nerror: %s: frame %d: oracle refused the view\n", source.c_str(), k);
                return 1;
              }
              const VisibilityComparison cmp =
                  oracle->compare(image, CullOutputs{run->objects, run->clusters});
              f.oracle_visible = cmp.oracle_visible;
              f.false_culls = cmp.false_culls;
              f.tightness = cmp.tightness();
              f.share = meter->measure(view, *oracle, image, CullOutputs{run->objects, run->clusters});
            }
            if (k == 0) rec.bytes = run->culler.structure_bytes();
            if (!o->frames_out.empty() && k % o->every == 0) {
              const VizFrame vf = run->viz_frame(
                  scene, cam, bounds, rec.scene + "  " + rec.structure + "  frame " + std::to_string(k));
              VizOptions vo;
              vo.width = size.width;
              vo.height = size.height;
              vo.samples = 1;
              char name[64];
              std::snprintf(name, sizeof name, "scene%02zu_%s_%05d.png", si, rec.structure.c_str(), k);
              const auto file = std::filesystem::path(o->frames_out) / name;
              if (write_color_png(render_visualisation(vf, vo), file) != RasterStatus::ok) {
                std::fprintf(stderr, "\nerror: %s: cannot write PNG\n", file.string().c_str());
                return 1;
              }
            }
            rec.frames.push_back(f);
            progress(++done, total, rec.scene + " " + rec.structure + " frame " + std::to_string(k + 1));
          }
          runs.push_back(std::move(rec));
        }
      }

      if (!o->csv.empty()) {
        std::ofstream csv(o->csv);
        csv << "scene,structure,frame,build_ms,bytes,objects,frustum_ms,portal_ms,backface_ms,occlusion_ms,"
               "cull_ms,"
               "objects_kept,clusters_kept,triangles_kept,frustum_culled,portal_culled,backface_culled,"
               "occlusion_culled,"
               "raster_ms,oracle_visible,false_culls,tightness,frustum_survivors,hidden_survivors,"
               "occlusion_share,cluster_frustum_survivors,cluster_hidden_survivors,cluster_occlusion_culled,"
               "cluster_occlusion_share\n";
        for (const RunRecord& r : runs) {
          for (std::size_t k = 0; k < r.frames.size(); ++k) {
            const FrameRecord& f = r.frames[k];
            char buf[512];
            std::snprintf(
                buf, sizeof buf,
                "%s,%s,%zu,%.4f,%zu,%zu,%.5f,%.5f,%.5f,%.5f,%.5f,%llu,%llu,%llu,%llu,%llu,%llu,%llu,",
                csv_field(r.scene).c_str(), r.structure.c_str(), k, r.build_ms, r.bytes, r.objects,
                f.frustum_ms, f.portal_ms, f.backface_ms, f.occlusion_ms, f.total_ms,
                static_cast<unsigned long long>(f.kept), static_cast<unsigned long long>(f.clusters_kept),
                static_cast<unsigned long long>(f.triangles_kept),
                static_cast<unsigned long long>(f.culled[0]), static_cast<unsigned long long>(f.culled[1]),
                static_cast<unsigned long long>(f.culled[2]), static_cast<unsigned long long>(f.culled[3]));
            csv << buf;
            if (std::isfinite(f.raster_ms)) csv << f.raster_ms;
            csv << ",";
            if (o->validate)
              csv << f.oracle_visible << "," << f.false_culls << "," << f.tightness;
            else
              csv << ",,";
            csv << share_csv(f.share, o->validate) << "\n";
          }
        }
        if (!csv) {
          std::fprintf(stderr, "error: %s: cannot write CSV\n", o->csv.c_str());
          return 1;
        }
      }

      // Markdown summary.
      std::string md;
      md +=
          "| scene | structure | build ms | bytes | cull ms median (p95) | frustum ms | portal ms | backface "
          "ms | "
          "occlusion ms | culled: frustum | portal | backface | occlusion | kept | false culls | "
          "occlusion share (culled/hidden) | cluster occlusion share |\n";
      md += "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
      std::uint64_t all_false = 0;
      for (const RunRecord& r : runs) {
        auto col = [&](auto get) {
          std::vector<double> v;
          for (const FrameRecord& f : r.frames) v.push_back(get(f));
          return v;
        };
        auto med_p95 = [&](auto get) {
          const auto v = col(get);
          char buf[64];
          std::snprintf(buf, sizeof buf, "%.3f (%.3f)", percentile(v, 0.5), percentile(v, 0.95));
          return std::string(buf);
        };
        auto frac = [&](int q) {
          double sum = 0.0;
          for (const FrameRecord& f : r.frames) sum += static_cast<double>(f.culled[q]);
          char buf[32];
          std::snprintf(buf, sizeof buf, "%.1f%%",
                        100.0 * sum / std::max(1.0, static_cast<double>(r.objects * r.frames.size())));
          return std::string(buf);
        };
        double kept = 0.0;
        std::uint64_t false_culls = 0;
        for (const FrameRecord& f : r.frames) {
          kept += static_cast<double>(f.kept);
          false_culls += f.false_culls;
        }
        all_false += false_culls;
        char head[256];
        std::snprintf(head, sizeof head, "| %s | %s | %.2f | %zu | ", r.scene.c_str(), r.structure.c_str(),
                      r.build_ms, r.bytes);
        char kept_s[32];
        std::snprintf(kept_s, sizeof kept_s, "%.1f%%",
                      100.0 * kept / std::max(1.0, static_cast<double>(r.objects * r.frames.size())));
        md += head + med_p95([](const FrameRecord& f) { return f.total_ms; }) + " | " +
              med_p95([](const FrameRecord& f) { return f.frustum_ms; }) + " | " +
              med_p95([](const FrameRecord& f) { return f.portal_ms; }) + " | " +
              med_p95([](const FrameRecord& f) { return f.backface_ms; }) + " | " +
              med_p95([](const FrameRecord& f) { return f.occlusion_ms; }) + " | " + frac(0) + " | " +
              frac(1) + " | " + frac(2) + " | " + frac(3) + " | " + kept_s + " | " +
              (o->validate ? std::to_string(false_culls) : std::string("n/a")) + " | " +
              share_cell(r.frames, false, o->validate) + " | " + share_cell(r.frames, true, o->validate) +
              " |\n";
      }
      std::printf("%s", md.c_str());
      if (!o->md.empty()) {
        std::ofstream out(o->md);
        out << "Culling per frame (ms) along each scene's camera path: " << o->frames << " frames at "
            << size.width << "x" << size.height << ", stages " << stages_to_string(stages)
            << ". Culled fractions are per object"
            << " over all frames; occlusion shares (with --validate) are occlusion-culled / hidden frustum"
            << " survivors (frustum survivors the Embree oracle does not see), pooled over all frames.\n\n"
            << md;
        if (!out) {
          std::fprintf(stderr, "error: %s: cannot write Markdown\n", o->md.c_str());
          return 1;
        }
      }
      if (!o->plot.empty()) {
        PlotPanel time_panel{"cull ms per frame", {}};
        PlotPanel frac_panel{"culled fraction", {}};
        PlotPanel share_panel{"occlusion share of hidden frustum survivors (objects)", {}};
        for (const RunRecord& r : runs) {
          PlotSeries t{runs.size() > structures.size() ? r.scene + " " + r.structure : r.structure, {}};
          PlotSeries c{t.label, {}};
          for (const FrameRecord& f : r.frames) {
            t.y.push_back(f.total_ms);
            c.y.push_back(1.0 - static_cast<double>(f.kept) /
                                    std::max<double>(1.0, static_cast<double>(r.objects)));
          }
          PlotSeries sh{t.label, {}};
          for (const FrameRecord& f : r.frames) sh.y.push_back(f.share.objects.share());  // NaN = gap
          share_panel.series.push_back(std::move(sh));
          time_panel.series.push_back(std::move(t));
          frac_panel.series.push_back(std::move(c));
        }
        const Framebuffer img =
            draw_plot(o->validate ? std::vector<PlotPanel>{time_panel, frac_panel, share_panel}
                                  : std::vector<PlotPanel>{time_panel, frac_panel},
                      "cullkit bench: " + stages_to_string(stages), "frame along the camera path", 1000, 640);
        if (write_color_png(img, o->plot) != RasterStatus::ok) {
          std::fprintf(stderr, "error: %s: cannot write PNG\n", o->plot.c_str());
          return 1;
        }
      }
      if (o->validate && all_false > 0) {
        std::fprintf(stderr, "error: %llu false culls (objects visible to the oracle but culled)\n",
                     static_cast<unsigned long long>(all_false));
        return 1;
      }
      return 0;
    });
  };
}

}  // namespace cullkit::cli
