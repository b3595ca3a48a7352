#pragma once
// A flight as one animated WebP (`bench --video`, `render --path --video`, the HTML report):
// each frame's culling picture (camera view and bird's-eye view side by side, stage colours,
// counters) rendered and encoded at once, and a few frames kept as PNG stills for the report.
#include "viz.hpp"
#include "webp_animation.hpp"

#include <string>
#include <vector>

namespace cullkit::cli {

/// Picture options whose camera panel (ViewMode::both, 1 sample) is exactly `camera` pixels,
/// the bird's-eye panel beside it: the flight's viewport shown at its own aspect.
[[nodiscard]] VizOptions video_viz_options(int camera_width, int camera_height);

/// One frame kept as a still.
struct VideoStill {
  int frame{0};     ///< Frame index in the flight.
  std::string png;  ///< PNG bytes.
};

/// Renders and encodes the frames of one flight.
class FlightVideo {
 public:
  /// `total_frames` frames will be added; `stills` of them (evenly spaced, first and last
  /// included) are kept as PNGs. Throws OutputError naming `file` (see WebpAnimation).
  FlightVideo(const VizOptions& viz, const WebpAnimationOptions& encoding, std::string file, int total_frames,
              int stills);
  /// Renders `frame` (std::runtime_error from the rasterizer) and appends it (OutputError).
  void add(const VizFrame& frame);
  /// The animated WebP's bytes (OutputError when no frame was added).
  [[nodiscard]] std::string finish();
  /// Stills kept so far.
  [[nodiscard]] const std::vector<VideoStill>& stills() const noexcept { return stills_; }
  /// Frames added.
  [[nodiscard]] int frames() const noexcept { return anim_.frames(); }
  /// Picture width, pixels.
  [[nodiscard]] int width() const noexcept { return viz_.width; }
  /// Picture height, pixels.
  [[nodiscard]] int height() const noexcept { return viz_.height; }
  /// Wall time spent drawing pictures, ms.
  [[nodiscard]] double draw_ms() const noexcept { return draw_ms_; }
  /// Wall time spent encoding (frames and assembly), ms.
  [[nodiscard]] double encode_ms() const noexcept { return encode_ms_; }

 private:
  VizOptions viz_;
  VizScratch scratch_;
  WebpAnimation anim_;
  std::string file_;
  std::vector<int> still_frames_;
  std::vector<VideoStill> stills_;
  double draw_ms_{0.0};
  double encode_ms_{0.0};
};

}  // namespace cullkit::cli
