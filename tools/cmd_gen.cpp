// `cullkit gen NAME:key=value,... --out FILE.glb`: a generated scene written as glTF 2.0.
#include "cli_common.hpp"
#include "commands.hpp"
#include "gltf_writer.hpp"

#include <cullkit/scene/load_error.hpp>
#include <cullkit/scene/scene_generators.hpp>

#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

namespace cullkit::cli {

CommandRunner add_gen_command(CLI::App& root) {
  struct Options {
    std::string spec;
    std::string out;
    bool json{false};
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = root.add_subcommand("gen", "Write a generated scene (city, rooms, scatter) as a glTF file");
  cmd->add_option("spec", o->spec,
                  "NAME:key=value,... (e.g. city:n=10000,seed=1; rooms:n=1000; scatter:n=5000,clustered=1)")
      ->required();
  cmd->add_option("--out", o->out, "Output file (.glb binary, or .gltf with a .bin beside it)")->required();
  cmd->add_flag("--json", o->json, "Print what was written as JSON");
  return [o] {
    std::string spec = o->spec.rfind("gen:", 0) == 0 ? o->spec.substr(4) : o->spec;
    Scene scene;
    try {
      scene = generate_scene(spec);
    } catch (const std::invalid_argument& e) {
      throw LoadError(spec, "", e.what());
    }
    const SceneStats st = compute_stats(scene);
    GltfWriteStats ws;
    try {
      ws = write_gltf(scene, o->out);
    } catch (const std::runtime_error& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      return 1;
    }
    if (o->json) {
      print_json({{"spec", spec},
                  {"out", o->out},
                  {"nodes", ws.nodes},
                  {"mesh_nodes", st.mesh_nodes},
                  {"meshes", ws.meshes},
                  {"triangles", st.scene_triangles},
                  {"cells", scene.cells.size()},
                  {"portals", scene.portals.size()},
                  {"buffer_bytes", ws.buffer_bytes}});
    } else {
      std::printf(
          "wrote %s: %zu nodes (%zu with meshes), %zu meshes, %zu triangles, %zu cells, %zu portals, %zu "
          "buffer bytes\n",
          o->out.c_str(), ws.nodes, st.mesh_nodes, ws.meshes, st.scene_triangles, scene.cells.size(),
          scene.portals.size(), ws.buffer_bytes);
    }
    return 0;
  };
}

}  // namespace cullkit::cli
