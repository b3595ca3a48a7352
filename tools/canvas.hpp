#pragma once
// 2D compositing on RGBA8 framebuffers for the tools' pictures: filled rectangles, alpha
// blending, nearest-neighbour blits, grey-scale depth insets and bitmap text (stb_easy_font).
// Lines come from the rasterizer (cullkit::draw_line_2d); nothing here rasterises triangles.
#include <cullkit/raster/framebuffer.hpp>

#include <glm/glm.hpp>

#include <span>
#include <string_view>

namespace cullkit::cli {

/// Blends `rgba` (alpha in [0, 1]) over the pixel rectangle [x0, x1) x [y0, y1) (clipped).
void fill_rect(Framebuffer& fb, int x0, int y0, int x1, int y1, const glm::vec4& rgba) noexcept;
/// Outline of the rectangle [x0, x1) x [y0, y1) one pixel wide.
void frame_rect(Framebuffer& fb, int x0, int y0, int x1, int y1, const glm::vec4& rgba) noexcept;
/// Copies `src` into `dst` with its top-left corner at (x, y) (clipped).
void blit(Framebuffer& dst, const Framebuffer& src, int x, int y) noexcept;
/// Draws `text` (ASCII, '\n' breaks lines) with its top-left at (x, y), `scale` pixels per font
/// unit (stb_easy_font glyphs are about 7 units tall). Returns the width drawn, pixels.
int draw_text(Framebuffer& fb, int x, int y, std::string_view text, const glm::vec4& rgba, int scale = 1);
/// Width and height of `text` in pixels at `scale`.
[[nodiscard]] glm::ivec2 text_size(std::string_view text, int scale = 1);
/// Draws a w x h grey-scale picture of a depth array (src_w x src_h, row 0 at the top) into the
/// rectangle at (x, y) with nearest sampling: nearest finite value white, farthest dark grey,
/// values equal to `empty` (or non-finite) black. `larger_is_nearer` for reversed depth.
void draw_depth_inset(Framebuffer& fb, int x, int y, int w, int h, std::span<const float> depth, int src_w,
                      int src_h, bool larger_is_nearer = false) noexcept;

}  // namespace cullkit::cli
