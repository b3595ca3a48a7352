#pragma once
// Small parsing and output helpers shared by the subcommands.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <string>

namespace cullkit::cli {

/// Image size "WxH".
struct ImageSize {
  int width{0};   ///< Pixels.
  int height{0};  ///< Pixels.
};

/// Parses "WxH" (each 1..16384); throws CLI::ValidationError on a bad value (exit 2).
inline ImageSize parse_size(const std::string& text) {
  ImageSize s;
  char x = 0;
  char extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &s.width, &x, &s.height, &extra) != 3 || (x != 'x' && x != 'X') ||
      s.width < 1 || s.height < 1 || s.width > 16384 || s.height > 16384) {
    throw CLI::ValidationError("--size", "expected WxH with 1 <= W, H <= 16384, got '" + text + "'");
  }
  return s;
}

/// Prints a JSON document on stdout with a trailing newline.
inline void print_json(const nlohmann::json& j) { std::printf("%s\n", j.dump(2).c_str()); }

}  // namespace cullkit::cli
