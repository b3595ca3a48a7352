#pragma once
// What culling saves the renderer: the same shaded draw (flat, one directional light) of the
// kept set and of the whole scene, timed. `bench` times both every frame; `render --stats`
// reports the medians of three after a warm-up draw.
#include <cullkit/culling/culler.hpp>
#include <cullkit/raster/camera.hpp>
#include <cullkit/raster/framebuffer.hpp>
#include <cullkit/raster/renderer.hpp>
#include <cullkit/scene/scene.hpp>

#include <span>

namespace cullkit::cli {

/// Draws the culler's objects whose entry in `objects` is CullReason::visible (every object
/// when `objects` is empty: the scene without culling) into `fb` through `camera`, flat-shaded,
/// and returns the wall time in ms (clear, begin() to end()); NaN when the renderer refuses the
/// frame.
[[nodiscard]] double timed_shaded_draw(Renderer& renderer, Framebuffer& fb, const Scene& scene,
                                       const Culler& culler, std::span<const CullReason> objects,
                                       const Camera& camera);

/// The kept set against the whole scene, ms.
struct RenderCost {
  double kept_ms{0.0};  ///< Objects culling kept.
  double all_ms{0.0};   ///< Every object (no culling).
  /// Fraction of the whole-scene draw time culling saved (1 - kept / all; NaN when all is 0).
  [[nodiscard]] double saved() const noexcept;
};

/// Medians of three timed draws each (after one untimed warm-up of each), width x height,
/// `samples` per pixel (1 or 4).
[[nodiscard]] RenderCost measure_render_cost(const Scene& scene, const Culler& culler,
                                             std::span<const CullReason> objects, const Camera& camera,
                                             int width, int height, int samples);

}  // namespace cullkit::cli
