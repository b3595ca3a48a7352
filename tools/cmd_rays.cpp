// `cullkit rays`: not built yet (its issue owns this file).
#include "commands.hpp"

#include <cstdio>

namespace cullkit::cli {

CommandRunner add_rays_command(CLI::App& root) {
  root.add_subcommand("rays", "(not yet available)");
  return [] {
    std::fprintf(stderr, "error: 'cullkit rays' is not available in this build yet\n");
    return 2;
  };
}

}  // namespace cullkit::cli
