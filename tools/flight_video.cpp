// A flight as an animated WebP (flight_video.hpp).
#include "flight_video.hpp"

#include "output_file.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace cullkit::cli {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace

VizOptions video_viz_options(int camera_width, int camera_height) {
  VizOptions o;
  o.view = ViewMode::both;
  o.samples = 1;
  o.height = camera_height;
  // camera_panel_size() gives the camera lround(0.62 W): search the W around width / 0.62
  // that rounds to exactly the requested camera width.
  const int guess = static_cast<int>(std::lround(camera_width / 0.62));
  o.width = guess;
  for (int w = std::max(1, guess - 3); w <= guess + 3; ++w) {
    o.width = w;
    if (camera_panel_size(o).x == camera_width) return o;
  }
  o.width = guess;
  return o;
}

FlightVideo::FlightVideo(const VizOptions& viz, const WebpAnimationOptions& encoding, std::string file,
                         int total_frames, int stills)
    : viz_(viz), anim_(viz.width, viz.height, encoding, file), file_(std::move(file)) {
  const int n = std::max(1, total_frames);
  const int s = std::clamp(stills, 0, n);
  for (int i = 0; i < s; ++i) {
    still_frames_.push_back(
        s == 1 ? 0 : static_cast<int>(std::lround(static_cast<double>(i) * (n - 1) / (s - 1))));
  }
}

void FlightVideo::add(const VizFrame& frame) {
  const int k = anim_.frames();
  auto t0 = Clock::now();
  const Framebuffer picture = render_visualisation(frame, viz_, nullptr, &scratch_);
  draw_ms_ += ms_since(t0);
  t0 = Clock::now();
  anim_.add(picture);
  if (std::find(still_frames_.begin(), still_frames_.end(), k) != still_frames_.end()) {
    stills_.push_back(VideoStill{k, encode_png(picture, file_)});
  }
  encode_ms_ += ms_since(t0);
}

std::string FlightVideo::finish() {
  const auto t0 = Clock::now();
  std::string bytes = anim_.finish();
  encode_ms_ += ms_since(t0);
  return bytes;
}

}  // namespace cullkit::cli
