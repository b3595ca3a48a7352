// `cullkit bench`: not built yet (its issue owns this file).
#include "commands.hpp"

#include <cstdio>

namespace cullkit::cli {

CommandRunner add_bench_command(CLI::App& root) {
  root.add_subcommand("bench", "(not yet available)");
  return [] {
    std::fprintf(stderr, "error: 'cullkit bench' is not available in this build yet\n");
    return 2;
  };
}

}  // namespace cullkit::cli
