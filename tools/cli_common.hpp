#pragma once
// Output helpers shared by the subcommands (option parsing is cli_parse.hpp).
#include "cli_parse.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <string>

namespace cullkit::cli {

/// Prints a JSON document on stdout with a trailing newline.
inline void print_json(const nlohmann::json& j) {
  std::printf("%s\n", j.dump(2).c_str());
}

}  // namespace cullkit::cli
