#pragma once
// What culling saves the renderer: the same shaded draw (flat, one directional light) of the
// kept set and of the whole scene, timed. `bench` times both every frame; `render --stats`
// reports the medians of three after a warm-up draw.
#include <cullkit/culling/culler.hpp>
#include <cullkit/raster/camera.hpp>
#include <cullkit/raster/framebuffer.hpp>
#include <cullkit/raster/renderer.hpp>
#include <cullkit/scene/scene.hpp>

#include <cstdint>
#include <span>
#include <vector>

namespace cullkit::cli {

/// The clustered objects' index buffers regrouped by cluster, built once per culler, so that the
/// kept set of a clustered mesh is drawn as an engine submits it: only its visible clusters
/// (gathered into one index buffer per primitive and draw).
struct ClusterDrawList {
  /// Indices [first, first + count) of one cluster within Primitive::indices.
  struct Range {
    std::uint32_t cluster{0};  ///< Global cluster index.
    std::uint32_t first{0};    ///< First index.
    std::uint32_t count{0};    ///< Index count (3 per triangle).
  };
  /// One primitive's indices sorted by cluster and its ranges.
  struct Prim {
    std::vector<std::uint32_t> indices;  ///< The primitive's triangles, grouped by cluster.
    std::vector<Range> ranges;           ///< In index order.
  };
  std::vector<std::vector<Prim>> objects;  ///< Per object; empty for objects that are one unit.
  std::vector<std::uint32_t> scratch;      ///< The visible clusters' indices of the primitive being drawn.

  /// Groups every clustered object's triangles (Culler::cluster_of_triangle()).
  ClusterDrawList(const Scene& scene, const Culler& culler);
};

/// Draws the kept set into `fb` through `camera`, flat-shaded: the objects whose entry in
/// `objects` is CullReason::visible, and of clustered ones (with `list`) only the clusters whose
/// entry in `clusters` is visible. With `objects` empty it draws every object whole (the scene
/// without culling). Returns the wall time in ms (clear, begin() to end()); NaN when the
/// renderer refuses the frame.
[[nodiscard]] double timed_shaded_draw(Renderer& renderer, Framebuffer& fb, const Scene& scene,
                                       const Culler& culler, ClusterDrawList* list,
                                       std::span<const CullReason> objects,
                                       std::span<const CullReason> clusters, const Camera& camera);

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
                                             std::span<const CullReason> objects,
                                             std::span<const CullReason> clusters, const Camera& camera,
                                             int width, int height, int samples);

}  // namespace cullkit::cli
