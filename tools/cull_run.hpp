#pragma once
// One culled frame for the tools: a Culler over a scene, its context and caller-owned outputs.
#include <cullkit/culling/culler.hpp>
#include <cullkit/raster/camera.hpp>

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
};

}  // namespace cullkit::cli
