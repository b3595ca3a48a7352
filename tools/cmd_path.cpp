// `cullkit path SCENE --out path.json`: a default Bézier camera path through a scene.
#include "cli_common.hpp"
#include "commands.hpp"
#include "path_io.hpp"
#include "scene_source.hpp"

#include <cstdio>
#include <memory>
#include <string>

namespace cullkit::cli {

CommandRunner add_path_command(CLI::App& root) {
  struct Options {
    std::string scene;
    std::string out;
    std::string kind{"auto"};
    float fovy{0.0f};
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = root.add_subcommand("path", "Write a default camera path (JSON) for a scene");
  cmd->add_option("scene", o->scene, "glTF file or gen:NAME:key=value,...")->required();
  cmd->add_option("--out", o->out, "Output path file (.json)")->required();
  cmd->add_option("--kind", o->kind, "auto (walk for scenes with portals, else orbit), orbit or walk")
      ->check(CLI::IsMember({"auto", "orbit", "walk"}));
  cmd->add_option("--fovy", o->fovy, "Vertical field of view in degrees (default 60 orbit, 70 walk)")
      ->check(CLI::Range(1.0f, 179.0f));
  return [o] {
    const Scene scene = open_scene_source(o->scene);
    CameraPathDesc desc;
    if (o->kind == "orbit") {
      desc = orbit_path(scene_bounds(scene));
    } else if (o->kind == "walk") {
      if (scene.cells.size() < 2 || scene.portals.empty()) {
        std::fprintf(stderr, "error: %s: --kind walk needs a scene with cells and portals\n",
                     o->scene.c_str());
        return 1;
      }
      desc = walk_path(scene);
    } else {
      desc = default_path(scene);
    }
    if (o->fovy > 0.0f) desc.fovy_degrees = o->fovy;
    try {
      write_path_file(desc, o->out);
    } catch (const PathFileError& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      return 1;
    }
    const CameraPath path(desc);
    std::printf("wrote %s: %s path, %zu waypoints, %s, length %.2f\n", o->out.c_str(),
                desc.look == LookMode::target ? "orbit" : "walk", desc.waypoints.size(),
                desc.spline.kind == SplineKind::c2_aframe ? "C2 A-frame spline" : "C1 Catmull-Rom spline",
                static_cast<double>(path.length()));
    return 0;
  };
}

}  // namespace cullkit::cli
