// cullkit: command-line front end. Exit codes: 0 success, 1 bad input or failed check, 2 usage.
#include "commands.hpp"
#include "scene_source.hpp"

#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/load_error.hpp>

#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <utility>
#include <vector>

int main(int argc, char** argv) {
  CLI::App app{"cullkit: scene-graph culling and spatial indexing"};
  app.require_subcommand(1);
  // Program-wide loader opt-ins for trusted files (docs/cli.md); accepted before or after the
  // subcommand's own arguments.
  app.fallthrough();
  cullkit::GltfLoadOptions load_options;
  app.add_flag("--allow-outside-uris", load_options.allow_outside_uris,
               "Trusted files only: let glTF buffer/image URIs resolve outside the scene's folder");
  app.add_flag("--no-memory-budget", load_options.unlimited_memory,
               "Trusted files only: lift the loader's memory budget (10x the input bytes + 64 MiB, "
               "at most 2 GiB)");
  using namespace cullkit::cli;
  std::vector<std::pair<CLI::App*, CommandRunner>> commands;
  auto add = [&](CommandRunner (*adder)(CLI::App&)) {
    const std::size_t before = app.get_subcommands({}).size();
    CommandRunner run = adder(app);
    auto subs = app.get_subcommands({});
    if (subs.size() > before) commands.emplace_back(subs.back(), std::move(run));
  };
  add(add_info_command);
  add(add_rays_command);
  add(add_raster_command);
  add(add_validate_command);
  add(add_render_command);
  add(add_path_command);
  add(add_bench_command);
  add(add_gen_command);
  add(add_demo_command);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  set_scene_load_options(load_options);
  try {
    for (auto& [sub, run] : commands) {
      if (sub->parsed()) return run();
    }
  } catch (const cullkit::LoadError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 2;
}
