#pragma once
// Output files that fail loudly: every write and the close are checked, so a full disk or an
// unwritable path is an error (exit 1, "error: FILE: reason") instead of a cut or empty file.
#include <cullkit/raster/framebuffer.hpp>

#include <stdexcept>
#include <string>
#include <string_view>

namespace cullkit::cli {

/// An output file could not be written; what() is "FILE: reason" (main() prints it, exit 1).
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Writes `bytes` to `file` (created or truncated); throws OutputError naming the failed step.
void write_output_file(const std::string& file, std::string_view bytes);
/// Encodes the colour plane as an RGBA PNG in memory (stb's callback writer, so no I/O is
/// hidden in stb); throws OutputError when there is no colour plane or encoding fails.
[[nodiscard]] std::string encode_png(const Framebuffer& fb, const std::string& file);
/// encode_png() then write_output_file().
void write_png_file(const Framebuffer& fb, const std::string& file);

}  // namespace cullkit::cli
