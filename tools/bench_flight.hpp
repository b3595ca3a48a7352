#pragma once
// The flight of `cullkit bench`: for one scene and one structure, a Culler built once culls
// every frame of the camera path (or of a fixed camera), draws the kept set, and with
// --validate compares each frame with the Embree oracle. The records feed the CSV, Markdown and
// plot writers (bench_report.hpp).
#include "animate_spec.hpp"
#include "cli_parse.hpp"
#include "progress.hpp"
#include "viz.hpp"

#include <cullkit/oracle/occlusion_meter.hpp>
#include <cullkit/raster/camera.hpp>
#include <cullkit/raster/camera_path.hpp>
#include <cullkit/scene/scene.hpp>

#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace cullkit::cli {

/// One culled frame.
struct FrameRecord {
  double frustum_ms{0}, portal_ms{0}, backface_ms{0}, occlusion_ms{0};  ///< Stage times.
  double total_ms{0};                                                   ///< Whole cull.
  double raster_ms{0};                                                  ///< Kept set drawn (NaN: skipped).
  double raster_all_ms{0};  ///< Whole scene drawn the same way, no culling (NaN: skipped).
  double update_ms{0};      ///< --animate: playing the frame's pose and rebuilding the culler over it.
  double time{NAN};         ///< --animate: the frame's animation time (seconds); NaN otherwise.
  std::uint64_t kept{0}, clusters_kept{0}, triangles_kept{0};  ///< What survived every stage.
  std::uint64_t culled[4]{};            ///< Objects culled per stage: frustum, portal, backface, occlusion.
  std::uint64_t clusters_culled[4]{};   ///< Clusters culled per stage (same order).
  std::uint64_t triangles_culled[4]{};  ///< Triangles culled per stage (same order).
  std::uint64_t oracle_visible{0};      ///< --validate: objects the oracle sees.
  std::uint64_t false_culls{0};         ///< --validate: seen but culled.
  double tightness{0};                  ///< --validate: culled / (objects - oracle_visible); NaN otherwise.
  OcclusionAccounting share;            ///< --validate: frustum/hidden survivors and occlusion culls.
};

/// One scene flown with one structure.
struct RunRecord {
  std::string scene;                ///< Scene label.
  std::string structure;            ///< Structure name.
  double build_ms{0.0};             ///< Culler build.
  std::size_t bytes{0};             ///< Culler::structure_bytes().
  std::size_t objects{0};           ///< Culling objects.
  std::size_t clusters{0};          ///< Meshlet clusters.
  std::uint64_t triangles{0};       ///< Triangles over all objects (the triangle fractions' base).
  std::vector<FrameRecord> frames;  ///< Per frame.
};

/// What every flight shares.
struct FlightSettings {
  ImageSize size;                     ///< Viewport.
  CullStage stages{CullStage::none};  ///< Stages run.
  int frames{1};                      ///< Frames per flight.
  bool validate{false};               ///< Compare with the oracle.
  bool raster{true};                  ///< Draw and time the kept set.
  std::string frames_out;             ///< Directory for every `every`-th frame's picture ("" none).
  int every{10};                      ///< Picture interval.
  /// Called with every frame's picture input after its timings (--video, --html); empty: none.
  std::function<void(const VizFrame& frame, int index)> on_frame;
  /// --animate: frame k poses the scene at animate->time(k) (frames = steps): its animations, or a
  /// generated scene's motion (gen:...,moving=F); the culler follows through set_world() +
  /// update() (rebuilt when meshes deform), timed as update_ms, and the oracle's geometry is
  /// updated.
  std::optional<AnimateSpec> animate;
  /// The scene's path or gen: spec (the generated motion comes from its moving= key).
  std::string source;
};

/// The camera of frame k (k in [0, frames)).
using FrameCamera = std::function<Camera(int frame)>;

/// Flies one scene with one structure (a copy of the scene when settings.animate moves it). Throws
/// std::invalid_argument when the culler cannot be built (the structure is not in this build),
/// std::runtime_error naming the scene and frame when a frame fails, OutputError when a picture cannot be
/// written.
[[nodiscard]] RunRecord fly(const Scene& scene, const std::string& label, std::size_t scene_index,
                            CullStructure structure, const FrameCamera& camera,
                            const FlightSettings& settings, Progress& progress);

}  // namespace cullkit::cli
