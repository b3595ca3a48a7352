// Framebuffer storage and PNG output (stb_image_write, compiled into this file with internal
// linkage: the installed library needs neither libstb nor its headers).
#include <cullkit/raster/framebuffer.hpp>

#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image_write.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace cullkit {

const char* to_string(RasterStatus status) noexcept {
  switch (status) {
    case RasterStatus::ok:
      return "ok";
    case RasterStatus::size_mismatch:
      return "size mismatch";
    case RasterStatus::non_finite_input:
      return "non-finite input (NaN or infinity)";
    case RasterStatus::bad_index:
      return "bad index (out of range or count not a multiple of 3)";
    case RasterStatus::bad_argument:
      return "bad argument (out of range)";
    case RasterStatus::io_error:
      return "i/o error";
    case RasterStatus::not_in_frame:
      return "call outside begin()/end()";
    case RasterStatus::declined:
      return "declined (nothing drawn by design; draw the triangles instead)";
  }
  return "unknown";
}

namespace {
void check_size(int width, int height) {
  if (width < 1 || height < 1 || width > max_image_side || height > max_image_side) {
    throw std::invalid_argument("Framebuffer: size " + std::to_string(width) + "x" + std::to_string(height) +
                                " outside 1.." + std::to_string(max_image_side));
  }
}
}  // namespace

Framebuffer::Framebuffer(int width, int height, bool with_color, bool with_depth)
    : width_(width), height_(height) {
  check_size(width, height);
  const std::size_t n = std::size_t(width) * std::size_t(height);
  if (with_color) owned_color_.assign(4 * n, 0);
  if (with_depth) owned_depth_.assign(n, 1.0f);
  color_ = owned_color_;
  depth_ = owned_depth_;
}

Framebuffer::Framebuffer(int width, int height, std::span<std::uint8_t> color, std::span<float> depth)
    : width_(width), height_(height), color_(color), depth_(depth) {
  check_size(width, height);
  const std::size_t n = std::size_t(width) * std::size_t(height);
  if (!color.empty() && color.size() != 4 * n) {
    throw std::invalid_argument("Framebuffer: colour buffer has " + std::to_string(color.size()) +
                                " bytes, expected " + std::to_string(4 * n));
  }
  if (!depth.empty() && depth.size() != n) {
    throw std::invalid_argument("Framebuffer: depth buffer has " + std::to_string(depth.size()) +
                                " floats, expected " + std::to_string(n));
  }
}

Framebuffer::Framebuffer(Framebuffer&& o) noexcept {
  *this = std::move(o);
}

Framebuffer& Framebuffer::operator=(Framebuffer&& o) noexcept {
  if (this == &o) return *this;
  const bool own_c = !o.owned_color_.empty();
  const bool own_d = !o.owned_depth_.empty();
  width_ = o.width_;
  height_ = o.height_;
  owned_color_ = std::move(o.owned_color_);
  owned_depth_ = std::move(o.owned_depth_);
  color_ = own_c ? std::span<std::uint8_t>(owned_color_) : o.color_;
  depth_ = own_d ? std::span<float>(owned_depth_) : o.depth_;
  o.width_ = o.height_ = 0;
  o.color_ = {};
  o.depth_ = {};
  return *this;
}

Framebuffer::~Framebuffer() = default;

glm::u8vec4 to_rgba8(const glm::vec4& c) noexcept {
  auto q = [](float v) {
    if (!(v > 0.0f)) return std::uint8_t{0};  // also NaN
    if (v >= 1.0f) return std::uint8_t{255};
    return std::uint8_t(v * 255.0f + 0.5f);
  };
  return {q(c.r), q(c.g), q(c.b), q(c.a)};
}

void Framebuffer::clear_color(const glm::vec4& rgba) noexcept {
  const glm::u8vec4 c = to_rgba8(rgba);
  const std::uint8_t px[4] = {c.r, c.g, c.b, c.a};
  if (color_.empty()) return;
  // One pixel, then doubling copies: a few large memcpy calls instead of a byte loop.
  std::memcpy(color_.data(), px, 4);
  for (std::size_t done = 4; done < color_.size();) {
    const std::size_t n = std::min(done, color_.size() - done);
    std::memcpy(color_.data() + done, color_.data(), n);
    done += n;
  }
}

void Framebuffer::clear_depth(float value) noexcept {
  std::fill(depth_.begin(), depth_.end(), value);
}

std::uint32_t Framebuffer::pixel(int x, int y) const noexcept {
  const std::size_t i = 4 * (std::size_t(y) * width_ + x);
  return std::uint32_t(color_[i]) | std::uint32_t(color_[i + 1]) << 8 | std::uint32_t(color_[i + 2]) << 16 |
         std::uint32_t(color_[i + 3]) << 24;
}

RasterStatus write_color_png(const Framebuffer& fb, const std::filesystem::path& file) {
  if (!fb.has_color()) return RasterStatus::size_mismatch;
  const int ok =
      stbi_write_png(file.string().c_str(), fb.width(), fb.height(), 4, fb.color().data(), fb.width() * 4);
  return ok != 0 ? RasterStatus::ok : RasterStatus::io_error;
}

RasterStatus write_depth_png(std::span<const float> depth, int width, int height,
                             const std::filesystem::path& file, float clear_value) {
  if (width < 1 || height < 1 || depth.size() != std::size_t(width) * std::size_t(height)) {
    return RasterStatus::size_mismatch;
  }
  // The near end is the smaller NDC z unless the clear value is the smaller (reversed-Z: clear 0).
  const bool reversed = clear_value <= 0.0f;
  float lo = std::numeric_limits<float>::infinity();
  float hi = -lo;
  for (float d : depth) {
    if (d != clear_value && std::isfinite(d)) lo = std::min(lo, d), hi = std::max(hi, d);
  }
  std::vector<std::uint8_t> grey(depth.size(), 0);
  const float range = hi > lo ? hi - lo : 1.0f;
  for (std::size_t i = 0; i < depth.size(); ++i) {
    const float d = depth[i];
    if (d == clear_value || !std::isfinite(d)) continue;
    float nearness = (d - lo) / range;  // 0 at lo
    if (!reversed) nearness = 1.0f - nearness;
    grey[i] = std::uint8_t(48.0f + 207.0f * std::clamp(nearness, 0.0f, 1.0f) + 0.5f);
  }
  const int ok = stbi_write_png(file.string().c_str(), width, height, 1, grey.data(), width);
  return ok != 0 ? RasterStatus::ok : RasterStatus::io_error;
}

RasterStatus write_depth_png(const Framebuffer& fb, const std::filesystem::path& file, float clear_value) {
  if (!fb.has_depth()) return RasterStatus::size_mismatch;
  return write_depth_png(fb.depth(), fb.width(), fb.height(), file, clear_value);
}

}  // namespace cullkit
