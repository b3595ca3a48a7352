// 2D compositing helpers for the tools' pictures.
#include "canvas.hpp"

#include <stb_easy_font.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace cullkit::cli {
namespace {

void blend(std::uint8_t* px, const glm::vec4& c) noexcept {
  const float a = std::clamp(c.a, 0.0f, 1.0f);
  for (int k = 0; k < 3; ++k) {
    const float v = (1.0f - a) * static_cast<float>(px[k]) + a * 255.0f * std::clamp(c[k], 0.0f, 1.0f);
    px[k] = static_cast<std::uint8_t>(std::lround(v));
  }
  px[3] = 255;
}

// stb_easy_font vertex: x, y, z, colour (16 bytes).
struct FontVertex {
  float x, y, z;
  unsigned char rgba[4];
};

}  // namespace

void fill_rect(Framebuffer& fb, int x0, int y0, int x1, int y1, const glm::vec4& rgba) noexcept {
  if (!fb.has_color()) return;
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, fb.width());
  y1 = std::min(y1, fb.height());
  auto color = fb.color();
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) blend(&color[(static_cast<std::size_t>(y) * fb.width() + x) * 4], rgba);
  }
}

void frame_rect(Framebuffer& fb, int x0, int y0, int x1, int y1, const glm::vec4& rgba) noexcept {
  fill_rect(fb, x0, y0, x1, y0 + 1, rgba);
  fill_rect(fb, x0, y1 - 1, x1, y1, rgba);
  fill_rect(fb, x0, y0 + 1, x0 + 1, y1 - 1, rgba);
  fill_rect(fb, x1 - 1, y0 + 1, x1, y1 - 1, rgba);
}

void blit(Framebuffer& dst, const Framebuffer& src, int x, int y) noexcept {
  if (!dst.has_color() || !src.has_color()) return;
  auto out = dst.color();
  auto in = src.color();
  for (int sy = 0; sy < src.height(); ++sy) {
    const int dy = y + sy;
    if (dy < 0 || dy >= dst.height()) continue;
    for (int sx = 0; sx < src.width(); ++sx) {
      const int dx = x + sx;
      if (dx < 0 || dx >= dst.width()) continue;
      const std::size_t s = (static_cast<std::size_t>(sy) * src.width() + sx) * 4;
      const std::size_t d = (static_cast<std::size_t>(dy) * dst.width() + dx) * 4;
      std::copy_n(&in[s], 4, &out[d]);
    }
  }
}

int draw_text(Framebuffer& fb, int x, int y, std::string_view text, const glm::vec4& rgba, int scale) {
  std::string buf(text);
  // About 270 bytes of vertices per character at most (stb_easy_font's own bound is ~ 4 quads x
  // 64 bytes per glyph on average; we size for the worst glyph).
  std::vector<FontVertex> verts(buf.size() * 4 * 20 + 64);
  const int quads = stb_easy_font_print(0.0f, 0.0f, buf.data(), nullptr, verts.data(),
                                        static_cast<int>(verts.size() * sizeof(FontVertex)));
  for (int q = 0; q < quads; ++q) {
    const FontVertex* v = &verts[static_cast<std::size_t>(q) * 4];
    const float lx = std::min({v[0].x, v[1].x, v[2].x, v[3].x});
    const float hx = std::max({v[0].x, v[1].x, v[2].x, v[3].x});
    const float ly = std::min({v[0].y, v[1].y, v[2].y, v[3].y});
    const float hy = std::max({v[0].y, v[1].y, v[2].y, v[3].y});
    fill_rect(fb, x + static_cast<int>(lx * scale), y + static_cast<int>(ly * scale),
              x + static_cast<int>(hx * scale), y + static_cast<int>(hy * scale), rgba);
  }
  return text_size(text, scale).x;
}

glm::ivec2 text_size(std::string_view text, int scale) {
  std::string buf(text);
  const int w = stb_easy_font_width(buf.data());
  int lines = 1;
  for (char c : text) lines += c == '\n' ? 1 : 0;
  // stb_easy_font_height() is not in every version; 12 units per line is its line pitch.
  stb_easy_font_spacing(0.0f);
  return {w * scale, lines * 12 * scale};
}

void draw_depth_inset(Framebuffer& fb, int x, int y, int w, int h, std::span<const float> depth, int src_w,
                      int src_h, bool larger_is_nearer) noexcept {
  if (w <= 0 || h <= 0 || src_w <= 0 || src_h <= 0 || depth.size() < static_cast<std::size_t>(src_w) * src_h)
    return;
  float lo = INFINITY;
  float hi = -INFINITY;
  for (float d : depth) {
    if (!std::isfinite(d)) continue;
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  auto color = fb.color();
  for (int j = 0; j < h; ++j) {
    const int py = y + j;
    if (py < 0 || py >= fb.height()) continue;
    const int sy = std::min(src_h - 1, j * src_h / h);
    for (int i = 0; i < w; ++i) {
      const int px = x + i;
      if (px < 0 || px >= fb.width()) continue;
      const int sx = std::min(src_w - 1, i * src_w / w);
      const float d = depth[static_cast<std::size_t>(sy) * src_w + sx];
      std::uint8_t g = 0;
      if (std::isfinite(d)) {
        float t = hi > lo ? (d - lo) / (hi - lo) : 0.0f;  // 0 = nearest (for larger_is_nearer = false)
        if (larger_is_nearer) t = 1.0f - t;
        // Near white, far dark grey; log-like curve so near detail is visible.
        g = static_cast<std::uint8_t>(std::lround(255.0f - 200.0f * std::sqrt(std::clamp(t, 0.0f, 1.0f))));
      }
      std::uint8_t* p = &color[(static_cast<std::size_t>(py) * fb.width() + px) * 4];
      p[0] = p[1] = p[2] = g;
      p[3] = 255;
    }
  }
}

}  // namespace cullkit::cli
