#pragma once
// The cullkit program's subcommands. Each add_*_command() registers its subcommand on `root`
// and returns the function main() calls after parsing; it returns the exit code
// (0 ok, 1 bad input or a failed check, 2 usage). LoadError escaping a runner becomes
// "error: FILE: PATH: reason" and exit 1 in main().
#include <CLI/CLI.hpp>

#include <functional>

namespace cullkit::cli {

/// Runs a parsed subcommand and returns its exit code.
using CommandRunner = std::function<int()>;

CommandRunner add_info_command(CLI::App& root);      ///< `cullkit info` (scene statistics).
CommandRunner add_rays_command(CLI::App& root);      ///< `cullkit rays` (index rays vs Embree).
CommandRunner add_raster_command(CLI::App& root);    ///< `cullkit raster` (fill rate, depth vs Embree).
CommandRunner add_validate_command(CLI::App& root);  ///< `cullkit validate` (culling vs oracle).
CommandRunner add_render_command(CLI::App& root);    ///< `cullkit render` (visualisation PNG).
CommandRunner add_path_command(CLI::App& root);      ///< `cullkit path` (Bézier camera path).
CommandRunner add_bench_command(CLI::App& root);     ///< `cullkit bench` (benchmark suite).
CommandRunner add_gen_command(CLI::App& root);       ///< `cullkit gen` (generated scene to glTF).
CommandRunner add_demo_command(CLI::App& root);      ///< `cullkit demo` (the README's main job).

}  // namespace cullkit::cli
