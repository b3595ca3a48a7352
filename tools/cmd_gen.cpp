// `cullkit gen`: not built yet (its issue owns this file).
#include "commands.hpp"

#include <cstdio>

namespace cullkit::cli {

CommandRunner add_gen_command(CLI::App& root) {
  root.add_subcommand("gen", "(not yet available)");
  return [] {
    std::fprintf(stderr, "error: 'cullkit gen' is not available in this build yet\n");
    return 2;
  };
}

}  // namespace cullkit::cli
