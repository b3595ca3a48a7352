#pragma once
// Wraps a subcommand runner so usage errors found after parsing (bad --size, --camera, ...)
// exit with 2 and a one-line message, like CLI11's own parse errors in main().
#include <CLI/CLI.hpp>

#include <cstdio>
#include <utility>

namespace cullkit::cli {

/// Runs `body`; CLI::ParseError (and CLI::ValidationError) becomes "error: ..." and exit 2.
template <class Body>
int run_with_usage_errors(Body&& body) {
  try {
    return std::forward<Body>(body)();
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
}

}  // namespace cullkit::cli
