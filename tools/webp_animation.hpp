#pragma once
// Animated WebP through Debian's libwebp (WebPAnimEncoder from libwebpmux): frames of one size
// in, one file that every current browser plays in an <img> out. Chosen over MP4 through
// ffmpeg's libraries because an animated WebP needs no container/codec negotiation, plays in an
// <img> (so a data: URI in the HTML report is enough), keeps sharp text and flat colours at a
// fraction of a GIF's size, and libwebp is a small library rather than the libav* stack.
#include <cullkit/raster/framebuffer.hpp>

#include <memory>
#include <string>

namespace cullkit::cli {

/// Encoding choices for an animation.
struct WebpAnimationOptions {
  int frame_ms{40};      ///< Display time of each frame, milliseconds (40 = 25 frames per second).
  float quality{80.0f};  ///< Lossy quality 0..100 (libwebp's scale).
  int method{2};         ///< libwebp effort 0 (fast) .. 6 (small); 2 keeps a 120-frame flight quick.
  bool lossless{false};  ///< Lossless frames (exact pixels, several times larger and slower).
};

/// Collects frames into one animated WebP. Not copyable; each add() encodes the frame at once,
/// so memory holds compressed frames only.
class WebpAnimation {
 public:
  /// An animation of width x height frames (1..16383 each, WebP's limit); throws OutputError
  /// naming `file` when the size is out of range or the encoder cannot be created.
  WebpAnimation(int width, int height, const WebpAnimationOptions& options, std::string file);
  ~WebpAnimation();
  WebpAnimation(const WebpAnimation&) = delete;
  WebpAnimation& operator=(const WebpAnimation&) = delete;

  /// Appends one frame (its colour plane, RGBA8, must be width x height); throws OutputError.
  void add(const Framebuffer& frame);
  /// Frames added so far.
  [[nodiscard]] int frames() const noexcept { return frames_; }
  /// Ends the animation and returns the file's bytes; throws OutputError when nothing was added
  /// or assembling fails. add() may not be called afterwards.
  [[nodiscard]] std::string finish();

 private:
  struct Encoder;
  std::unique_ptr<Encoder> enc_;
  int width_;
  int height_;
  WebpAnimationOptions options_;
  std::string file_;
  int frames_{0};
  bool finished_{false};
};

}  // namespace cullkit::cli
