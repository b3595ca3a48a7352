// cullkit: command-line front end. Exit codes: 0 success, 1 bad input or failed check, 2 usage.
#include "commands.hpp"

#include <cullkit/scene/load_error.hpp>

#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <utility>
#include <vector>

int main(int argc, char** argv) {
  CLI::App app{"cullkit: scene-graph culling and spatial indexing"};
  app.require_subcommand(1);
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
