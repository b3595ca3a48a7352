#pragma once
// Helpers for the CLI tests: run the built `cullkit` program, capture exit code, stdout and
// stderr, read PNG headers and decode PNGs, and make scratch directories.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <stb/stb_image.h>

namespace cullkit::test {

/// Result of one program run.
struct CliResult {
  int code{-1};     ///< Exit code (-1 when it did not exit normally).
  std::string out;  ///< stdout.
  std::string err;  ///< stderr.
};

/// Whole file as a string (empty when missing).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// The fields of `s` between separators `sep` (a trailing separator ends the last field).
inline std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(s);
  while (std::getline(in, cur, sep)) out.push_back(cur);
  return out;
}

/// One CSV record (RFC 4180 quoting: "a,b" is one field, "" is a quote).
inline std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        out.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

/// A fresh scratch directory under the build tree (removed by the caller's TempDir).
struct TempDir {
  std::filesystem::path path;  ///< The directory.
  explicit TempDir(const std::string& tag) {
    std::random_device rd;
    path = std::filesystem::path(CULLKIT_BINARY_DIR) / "test-scratch" / (tag + "-" + std::to_string(rd()));
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  /// A file inside the directory.
  [[nodiscard]] std::string file(const std::string& name) const { return (path / name).string(); }
};

/// Runs `cullkit ARGS` (ARGS already shell-quoted where needed) and captures its output.
inline CliResult run_cli(const std::string& args, const TempDir& dir) {
  const std::string out = dir.file("stdout.txt");
  const std::string err = dir.file("stderr.txt");
  const std::string cmd =
      std::string("'") + CULLKIT_CLI_PATH + "' " + args + " >'" + out + "' 2>'" + err + "'";
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

/// Runs `cullkit ARGS` with stdout read through a pipe and stderr dropped (no scratch files;
/// `err` stays empty).
inline CliResult run_cli_stdout(const std::string& args) {
  const std::string cmd = std::string("'") + CULLKIT_CLI_PATH + "' " + args + " 2>/dev/null";
  CliResult r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) r.out.append(buf, n);
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// Number of lines in a string (a final line without '\n' counts).
inline std::size_t line_count(const std::string& s) {
  std::size_t n = 0;
  for (char c : s) n += c == '\n' ? 1 : 0;
  return n + (!s.empty() && s.back() != '\n' ? 1 : 0);
}

/// Width and height from a PNG's IHDR chunk; {0, 0} when the file is not a PNG.
inline std::pair<int, int> png_size(const std::filesystem::path& p) {
  const std::string d = slurp(p);
  static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (d.size() < 33 || d.compare(0, 8, std::string(reinterpret_cast<const char*>(sig), 8)) != 0 ||
      d.compare(12, 4, "IHDR") != 0) {
    return {0, 0};
  }
  auto be32 = [&](std::size_t o) {
    return static_cast<int>((static_cast<std::uint32_t>(static_cast<unsigned char>(d[o])) << 24) |
                            (static_cast<std::uint32_t>(static_cast<unsigned char>(d[o + 1])) << 16) |
                            (static_cast<std::uint32_t>(static_cast<unsigned char>(d[o + 2])) << 8) |
                            static_cast<std::uint32_t>(static_cast<unsigned char>(d[o + 3])));
  };
  return {be32(16), be32(20)};
}

/// A decoded RGBA image.
struct Image {
  int width{0};                     ///< Pixels.
  int height{0};                    ///< Pixels.
  std::vector<unsigned char> rgba;  ///< 4 bytes per pixel.
  /// Number of distinct colours (a blank image has 1).
  [[nodiscard]] std::size_t distinct_colors() const {
    std::vector<std::uint32_t> c;
    for (std::size_t i = 0; i + 3 < rgba.size(); i += 4) {
      c.push_back(rgba[i] | (rgba[i + 1] << 8) | (rgba[i + 2] << 16) |
                  (static_cast<std::uint32_t>(rgba[i + 3]) << 24));
    }
    std::sort(c.begin(), c.end());
    return static_cast<std::size_t>(std::unique(c.begin(), c.end()) - c.begin());
  }
};

/// Pixels whose colour (RGB) differs between two images of the same size, from row `first_row`
/// down (the CLI's counter text above row 120 holds timings that differ from run to run); the
/// sum of the sizes when the sizes differ.
inline std::size_t differing_pixels(const Image& a, const Image& b, int first_row = 120) {
  if (a.rgba.size() != b.rgba.size()) return a.rgba.size() + b.rgba.size();
  std::size_t n = 0;
  for (std::size_t i = static_cast<std::size_t>(first_row) * 4u * static_cast<std::size_t>(a.width);
       i + 3 < a.rgba.size(); i += 4) {
    n += a.rgba[i] != b.rgba[i] || a.rgba[i + 1] != b.rgba[i + 1] || a.rgba[i + 2] != b.rgba[i + 2];
  }
  return n;
}

/// Decodes a PNG fully with stb_image (fails the test when it cannot).
inline Image decode_png(const std::filesystem::path& p) {
  Image img;
  int channels = 0;
  unsigned char* data = stbi_load(p.string().c_str(), &img.width, &img.height, &channels, 4);
  EXPECT_NE(data, nullptr) << p << ": " << (stbi_failure_reason() ? stbi_failure_reason() : "");
  if (data == nullptr) return img;
  img.rgba.assign(data, data + static_cast<std::size_t>(img.width) * img.height * 4);
  stbi_image_free(data);
  return img;
}

/// True when `err` is exactly one line starting with "error: ".
inline bool one_line_error(const std::string& err) {
  return err.rfind("error: ", 0) == 0 && line_count(err) == 1;
}

}  // namespace cullkit::test
