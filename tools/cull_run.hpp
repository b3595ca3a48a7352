#pragma once
// One culled frame for the tools: a Culler over a scene, its context and caller-owned outputs.
#include <cullkit/culling/culler.hpp>
#include <cullkit/raster/camera.hpp>

#include "viz.hpp"

#include <string>

#include <vector>

namespace cullkit::cli {

/// A culler with its per-view scratch and result buffers.
struct CullRun {
  Culler culler;                     ///< Built once.
  CullContext context;               ///< Per-view scratch.
  std::vector<CullReason> objects;   ///< One per object.
  std::vector<CullReason> clusters;  ///< One per cluster.
  CullStats stats;                   ///< Last frame's counters.

  /// Builds the culler (throws std::invalid_argument on a bad configuration).
  CullRun(const Scene& scene, const CullerConfig& config);
  /// Culls one camera at a viewport of width x height; returns the status.
  [[nodiscard]] CullStatus cull(const Camera& camera, int width, int height);
  /// The last frame as visualisation input (spans into this run: valid while it lives and until
  /// the next cull()); `camera` is the culled camera, `bounds` the scene's.
  [[nodiscard]] VizFrame viz_frame(const Scene& scene, const Camera& camera, const Aabb& bounds,
                                   std::string title) const;
};

}  // namespace cullkit::cli
