#pragma once
// Per-frame counters and times of a cull() call.
#include <cstdint>

namespace cullkit {

/// What one stage saw and removed in one frame.
struct StageCounters {
  std::uint64_t objects_tested{0};    ///< Objects that reached this stage.
  std::uint64_t objects_culled{0};    ///< Objects this stage removed.
  std::uint64_t clusters_tested{0};   ///< Clusters that reached this stage.
  std::uint64_t clusters_culled{0};   ///< Clusters this stage removed.
  std::uint64_t triangles_tested{0};  ///< Triangles (of the units above) reaching the stage.
  std::uint64_t triangles_culled{0};  ///< Triangles removed by this stage.
  double ms{0.0};                     ///< Wall time of the stage, milliseconds.

  /// Objects kept by this stage.
  [[nodiscard]] std::uint64_t objects_kept() const noexcept { return objects_tested - objects_culled; }
  /// Clusters kept by this stage.
  [[nodiscard]] std::uint64_t clusters_kept() const noexcept { return clusters_tested - clusters_culled; }
  /// Triangles kept by this stage.
  [[nodiscard]] std::uint64_t triangles_kept() const noexcept { return triangles_tested - triangles_culled; }
};

/// Counters of a whole cull() call.
struct CullStats {
  StageCounters frustum;                  ///< Frustum stage.
  StageCounters portal;                   ///< Portal stage.
  StageCounters backface;                 ///< Cluster backface stage.
  StageCounters occlusion;                ///< Occlusion stage.
  std::uint64_t objects_visible{0};       ///< Objects left visible.
  std::uint64_t clusters_visible{0};      ///< Clusters left visible.
  std::uint64_t triangles_visible{0};     ///< Triangles of the visible units.
  std::uint64_t nodes_visited{0};         ///< Hierarchy nodes classified by the frustum stage.
  std::uint64_t nodes_inside{0};          ///< Nodes found fully inside (subtree emitted untested).
  std::uint64_t portal_cells_visited{0};  ///< Cells entered by the portal traversal.
  std::uint64_t portal_frusta{0};         ///< Narrowed frusta built.
  bool portal_fallback{false};            ///< Portal stage kept everything (no camera cell / limits).
  bool occlusion_rested{false};           ///< Occlusion stage rested (OcclusionConfig::futile_frames).
  std::uint64_t occluders_drawn{0};       ///< Units rasterised as occluders.
  std::uint64_t occluder_triangles{0};    ///< Triangles rasterised as occluders.
  double total_ms{0.0};                   ///< Wall time of cull(), milliseconds.
};

}  // namespace cullkit
