// `cullkit info SCENE [--json]`: counts, exact world bounds and load warnings of a glTF file or a
// generated scene ("gen:NAME:key=value,..."). Bad input is a LoadError, which main() prints as
// "error: FILE: PATH: reason" with exit code 1.
#include "cli_common.hpp"
#include "commands.hpp"
#include "gltf_node_map.hpp"
#include "scene_source.hpp"

#include <cullkit/scene/scene_generators.hpp>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <memory>
#include <string>

namespace cullkit::cli {

namespace {

struct InfoArgs {
  std::string scene;
  bool json{false};
};

nlohmann::json vec3_json(const glm::vec3& v) {
  return nlohmann::json::array({v.x, v.y, v.z});
}

int run_info(const InfoArgs& args) {
  const Scene scene = open_scene_source(args.scene);
  const SceneStats s = compute_stats(scene);
  if (args.json) {
    nlohmann::json bounds = nullptr;  // no instanced vertex: no box
    if (!s.bounds.empty()) bounds = {{"min", vec3_json(s.bounds.min)}, {"max", vec3_json(s.bounds.max)}};
    print_json({{"nodes", s.nodes},
                {"mesh_nodes", s.mesh_nodes},
                {"meshes", s.meshes},
                {"primitives", s.primitives},
                {"vertices", s.vertices},
                {"mesh_triangles", s.mesh_triangles},
                {"scene_triangles", s.scene_triangles},
                {"bounds", bounds},
                {"closed_meshes", s.closed_meshes},
                {"warnings", scene.warnings}});
    return 0;
  }
  std::printf("scene           %s\n", args.scene.c_str());
  std::printf("nodes           %zu (%zu with a mesh, hierarchy depth %zu)\n", s.nodes, s.mesh_nodes,
              scene.graph.depth());
  std::printf("meshes          %zu (%zu closed), %zu primitives, %zu vertices\n", s.meshes, s.closed_meshes,
              s.primitives, s.vertices);
  std::printf("triangles       %zu in meshes, %zu as instanced in the scene\n", s.mesh_triangles,
              s.scene_triangles);
  if (s.bounds.empty()) {
    std::printf("bounds          (empty)\n");
  } else {
    std::printf("bounds          min (%g, %g, %g)  max (%g, %g, %g)\n", s.bounds.min.x, s.bounds.min.y,
                s.bounds.min.z, s.bounds.max.x, s.bounds.max.y, s.bounds.max.z);
  }
  std::printf("cameras         %zu\n", scene.cameras.size());
  const GltfNodeMap nodes(args.scene, scene);
  for (const CameraDesc& c : scene.cameras) {
    const std::int64_t g = nodes.camera_index(c.node);
    std::printf("  - %s%s'%s' (%s)\n", g >= 0 ? "gltf:" : "", g >= 0 ? (std::to_string(g) + " ").c_str() : "",
                c.name.c_str(), c.kind == CameraDesc::Kind::perspective ? "perspective" : "orthographic");
  }
  if (!scene.cells.empty())
    std::printf("cells/portals   %zu / %zu\n", scene.cells.size(), scene.portals.size());
  std::printf("warnings        %zu\n", scene.warnings.size());
  for (const std::string& w : scene.warnings) std::printf("  - %s\n", w.c_str());
  return 0;
}

}  // namespace

CommandRunner add_info_command(CLI::App& root) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd =
      root.add_subcommand("info", "Print scene statistics (counts, exact world bounds, warnings)");
  cmd->add_option("SCENE", args->scene, "glTF file (.gltf/.glb) or generated scene gen:NAME:key=value,...")
      ->required();
  cmd->add_flag("--json", args->json,
                "Print JSON (fields: nodes, mesh_nodes, meshes, primitives, vertices, "
                "mesh_triangles, scene_triangles, bounds, closed_meshes, warnings)");
  return [args] { return run_info(*args); };
}

}  // namespace cullkit::cli
