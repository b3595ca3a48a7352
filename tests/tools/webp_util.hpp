#pragma once
// Decodes animated WebPs for the CLI tests with libwebp's demux API (WebPAnimDecoder), an
// implementation independent of the encoder path the program uses.
#include <gtest/gtest.h>

#include <webp/demux.h>

#include <cstdint>
#include <string>
#include <vector>

namespace cullkit::test {

/// Every frame of an animation, fully composited RGBA.
struct Animation {
  int width{0};                                 ///< Canvas pixels.
  int height{0};                                ///< Canvas pixels.
  int loop_count{-1};                           ///< 0 = forever.
  std::vector<std::vector<std::uint8_t>> rgba;  ///< One canvas per frame.
  std::vector<int> timestamps_ms;               ///< End time of each frame.
};

/// Decodes `bytes` (fails the test when they are not an animated WebP).
inline Animation decode_webp_animation(const std::string& bytes) {
  Animation a;
  WebPData data{reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()};
  WebPAnimDecoderOptions opt;
  EXPECT_TRUE(WebPAnimDecoderOptionsInit(&opt));
  opt.color_mode = MODE_RGBA;
  opt.use_threads = 0;
  WebPAnimDecoder* dec = WebPAnimDecoderNew(&data, &opt);
  EXPECT_NE(dec, nullptr) << "not a WebP animation (" << bytes.size() << " bytes)";
  if (dec == nullptr) return a;
  WebPAnimInfo info;
  EXPECT_TRUE(WebPAnimDecoderGetInfo(dec, &info));
  a.width = static_cast<int>(info.canvas_width);
  a.height = static_cast<int>(info.canvas_height);
  a.loop_count = static_cast<int>(info.loop_count);
  while (WebPAnimDecoderHasMoreFrames(dec)) {
    std::uint8_t* buf = nullptr;
    int ts = 0;
    if (!WebPAnimDecoderGetNext(dec, &buf, &ts)) {
      ADD_FAILURE() << "frame " << a.rgba.size() << " does not decode";
      break;
    }
    a.rgba.emplace_back(buf, buf + static_cast<std::size_t>(a.width) * a.height * 4);
    a.timestamps_ms.push_back(ts);
  }
  EXPECT_EQ(a.rgba.size(), info.frame_count);
  WebPAnimDecoderDelete(dec);
  return a;
}

/// Pixels of frame `f` inside [x0, x1) x [y0, y1) for which `pred(r, g, b)` holds.
template <class Pred>
std::size_t count_pixels(const Animation& a, std::size_t f, int x0, int y0, int x1, int y1, Pred pred) {
  std::size_t n = 0;
  for (int y = std::max(0, y0); y < std::min(a.height, y1); ++y) {
    for (int x = std::max(0, x0); x < std::min(a.width, x1); ++x) {
      const std::uint8_t* p = &a.rgba[f][(static_cast<std::size_t>(y) * a.width + x) * 4];
      n += pred(p[0], p[1], p[2]) ? 1 : 0;
    }
  }
  return n;
}

/// Pixels that differ by more than `tol` in some channel between frames f and g.
inline std::size_t changed_pixels(const Animation& a, std::size_t f, std::size_t g, int tol = 24) {
  std::size_t n = 0;
  for (std::size_t i = 0; i + 3 < a.rgba[f].size(); i += 4) {
    for (int c = 0; c < 3; ++c) {
      if (std::abs(static_cast<int>(a.rgba[f][i + c]) - static_cast<int>(a.rgba[g][i + c])) > tol) {
        ++n;
        break;
      }
    }
  }
  return n;
}

}  // namespace cullkit::test
