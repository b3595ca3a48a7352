#pragma once
// Images the rasterizer draws into: RGBA8 colour (sRGB-less, straight 8-bit per channel, row 0 at
// the top) and 32-bit float depth (NDC z, see camera.hpp), each either owned or caller-owned.
#include <cullkit/raster/camera.hpp>

#include <glm/glm.hpp>

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace cullkit {

/// Result codes of raster operations (hot paths return these instead of throwing).
enum class RasterStatus : std::uint8_t {
  ok,                ///< Success.
  size_mismatch,     ///< A buffer does not have width * height elements (or sizes disagree).
  non_finite_input,  ///< A vertex, matrix or parameter is NaN or infinite.
  bad_index,         ///< An index is >= the vertex count, or the index count is not a multiple of 3.
  bad_argument,      ///< A parameter is out of its documented range.
  io_error,          ///< A file could not be written.
  not_in_frame,      ///< draw()/end() outside begin()...end().
  declined,          ///< Nothing drawn by design (OcclusionBuffer::draw_convex: draw the triangles).
};

/// Human-readable name of a status ("ok", "size mismatch", ...).
[[nodiscard]] const char* to_string(RasterStatus status) noexcept;

/// Largest accepted image side in pixels (the fixed-point guard band is sized for it).
inline constexpr int max_image_side = 16384;

/// An RGBA8 colour + float depth image. Either plane may be absent (empty span).
class Framebuffer {
 public:
  /// An empty 0 x 0 framebuffer.
  Framebuffer() = default;
  /// Owned buffers of width x height (1..max_image_side); throws std::invalid_argument otherwise.
  Framebuffer(int width, int height, bool with_color = true, bool with_depth = true);
  /// Caller-owned buffers: color has 4 * width * height bytes (or is empty), depth width * height
  /// floats (or is empty). Throws std::invalid_argument naming the mismatch.
  Framebuffer(int width, int height, std::span<std::uint8_t> color, std::span<float> depth);

  Framebuffer(const Framebuffer&) = delete;
  Framebuffer& operator=(const Framebuffer&) = delete;
  /// Moves (caller-owned spans keep pointing at the caller's memory).
  Framebuffer(Framebuffer&&) noexcept;
  /// Moves.
  Framebuffer& operator=(Framebuffer&&) noexcept;
  ~Framebuffer();

  /// Width in pixels.
  [[nodiscard]] int width() const noexcept { return width_; }
  /// Height in pixels.
  [[nodiscard]] int height() const noexcept { return height_; }
  /// Colour bytes, RGBA, row-major from the top row; empty when absent.
  [[nodiscard]] std::span<std::uint8_t> color() noexcept { return color_; }
  /// Colour bytes (read-only).
  [[nodiscard]] std::span<const std::uint8_t> color() const noexcept { return color_; }
  /// Depth values (NDC z), row-major from the top row; empty when absent.
  [[nodiscard]] std::span<float> depth() noexcept { return depth_; }
  /// Depth values (read-only).
  [[nodiscard]] std::span<const float> depth() const noexcept { return depth_; }
  /// True when there is a colour plane.
  [[nodiscard]] bool has_color() const noexcept { return !color_.empty(); }
  /// True when there is a depth plane.
  [[nodiscard]] bool has_depth() const noexcept { return !depth_.empty(); }

  /// Fills the colour plane with an RGBA colour in [0, 1] (clamped, rounded to 8 bits).
  void clear_color(const glm::vec4& rgba) noexcept;
  /// Fills the depth plane with `value` (use far_depth(convention)).
  void clear_depth(float value) noexcept;
  /// RGBA8 of pixel (x, y), packed little-endian R | G << 8 | B << 16 | A << 24. Unchecked.
  [[nodiscard]] std::uint32_t pixel(int x, int y) const noexcept;
  /// Depth of pixel (x, y). Unchecked.
  [[nodiscard]] float depth_at(int x, int y) const noexcept { return depth_[std::size_t(y) * width_ + x]; }

 private:
  int width_{0};
  int height_{0};
  std::vector<std::uint8_t> owned_color_;
  std::vector<float> owned_depth_;
  std::span<std::uint8_t> color_;
  std::span<float> depth_;
};

/// Converts a linear [0, 1] RGBA colour to 8 bits per channel (clamped, rounded).
[[nodiscard]] glm::u8vec4 to_rgba8(const glm::vec4& rgba) noexcept;

/// Writes the colour plane as an RGBA PNG (stb_image_write). io_error when it cannot be written,
/// size_mismatch when there is no colour plane.
[[nodiscard]] RasterStatus write_color_png(const Framebuffer& fb, const std::filesystem::path& file);
/// Writes the depth plane as an 8-bit grey-scale PNG: nearest drawn depth white, farthest drawn
/// depth dark grey (linear in NDC z over the drawn range), pixels still at `clear_value` black.
[[nodiscard]] RasterStatus write_depth_png(const Framebuffer& fb, const std::filesystem::path& file,
                                           float clear_value);
/// Same as write_depth_png for a bare depth array of width x height floats.
[[nodiscard]] RasterStatus write_depth_png(std::span<const float> depth, int width, int height,
                                           const std::filesystem::path& file, float clear_value);

}  // namespace cullkit
