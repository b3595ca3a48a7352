// Animated WebP encoding (webp_animation.hpp).
#include "webp_animation.hpp"

#include "output_file.hpp"

#include <webp/encode.h>
#include <webp/mux.h>

namespace cullkit::cli {

struct WebpAnimation::Encoder {
  WebPAnimEncoder* enc{nullptr};
  ~Encoder() {
    if (enc != nullptr) WebPAnimEncoderDelete(enc);
  }
};

WebpAnimation::WebpAnimation(int width, int height, const WebpAnimationOptions& options, std::string file)
    : enc_(std::make_unique<Encoder>()),
      width_(width),
      height_(height),
      options_(options),
      file_(std::move(file)) {
  if (width < 1 || height < 1 || width > WEBP_MAX_DIMENSION || height > WEBP_MAX_DIMENSION) {
    throw OutputError(file_ + ": animation size " + std::to_string(width) + "x" + std::to_string(height) +
                      " is outside WebP's 1..16383");
  }
  if (options.frame_ms < 1) throw OutputError(file_ + ": frame time must be at least 1 ms");
  WebPAnimEncoderOptions eo;
  if (!WebPAnimEncoderOptionsInit(&eo)) throw OutputError(file_ + ": libwebp version mismatch");
  eo.anim_params.loop_count = 0;         // loop forever, as a flythrough on a page should
  eo.anim_params.bgcolor = 0xff000000u;  // opaque black (ARGB)
  eo.allow_mixed = 0;
  // Key frames every few frames bound the cost of seeking/looping without the slow
  // minimize_size search.
  eo.kmin = 9;
  eo.kmax = 16;
  enc_->enc = WebPAnimEncoderNew(width, height, &eo);
  if (enc_->enc == nullptr) throw OutputError(file_ + ": cannot create the WebP animation encoder");
}

WebpAnimation::~WebpAnimation() = default;

void WebpAnimation::add(const Framebuffer& frame) {
  if (finished_) throw OutputError(file_ + ": frame added after the animation was finished");
  if (!frame.has_color() || frame.width() != width_ || frame.height() != height_) {
    throw OutputError(file_ + ": frame " + std::to_string(frames_) + " is " + std::to_string(frame.width()) +
                      "x" + std::to_string(frame.height()) + ", the animation is " + std::to_string(width_) +
                      "x" + std::to_string(height_));
  }
  WebPConfig config;
  if (!WebPConfigInit(&config)) throw OutputError(file_ + ": libwebp version mismatch");
  config.lossless = options_.lossless ? 1 : 0;
  config.quality = options_.quality;
  config.method = options_.method;
  if (!WebPValidateConfig(&config)) throw OutputError(file_ + ": invalid WebP settings (quality/method)");
  WebPPicture pic;
  if (!WebPPictureInit(&pic)) throw OutputError(file_ + ": libwebp version mismatch");
  pic.width = width_;
  pic.height = height_;
  pic.use_argb = 1;
  struct PictureGuard {
    WebPPicture* p;
    ~PictureGuard() { WebPPictureFree(p); }
  } guard{&pic};
  if (!WebPPictureImportRGBA(&pic, frame.color().data(), width_ * 4)) {
    throw OutputError(file_ + ": out of memory importing frame " + std::to_string(frames_));
  }
  const int timestamp = frames_ * options_.frame_ms;
  if (!WebPAnimEncoderAdd(enc_->enc, &pic, timestamp, &config)) {
    throw OutputError(file_ + ": encoding frame " + std::to_string(frames_) +
                      " failed: " + WebPAnimEncoderGetError(enc_->enc));
  }
  ++frames_;
}

std::string WebpAnimation::finish() {
  if (finished_) throw OutputError(file_ + ": animation finished twice");
  if (frames_ == 0) throw OutputError(file_ + ": no frames to write");
  finished_ = true;
  // The closing NULL frame sets the last frame's duration.
  if (!WebPAnimEncoderAdd(enc_->enc, nullptr, frames_ * options_.frame_ms, nullptr)) {
    throw OutputError(file_ + ": closing the animation failed: " + WebPAnimEncoderGetError(enc_->enc));
  }
  WebPData data;
  WebPDataInit(&data);
  if (!WebPAnimEncoderAssemble(enc_->enc, &data)) {
    throw OutputError(file_ + ": assembling the animation failed: " + WebPAnimEncoderGetError(enc_->enc));
  }
  std::string out(reinterpret_cast<const char*>(data.bytes), data.size);
  WebPDataClear(&data);
  return out;
}

}  // namespace cullkit::cli
