#pragma once
// The culling visualisation shared by `render`, `bench --frames-out` and `demo`: the composed
// picture (camera view with culled objects ghosted by stage, bird's-eye view, occlusion insets,
// counters and legend) and its `--overlay` switches.
#include <cullkit/culling/culler.hpp>
#include <cullkit/raster/camera.hpp>
#include <cullkit/raster/framebuffer.hpp>
#include <cullkit/raster/renderer.hpp>
#include <cullkit/scene/scene.hpp>

#include <nlohmann/json.hpp>

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace cullkit::cli {

/// Which panels the picture has.
enum class ViewMode { camera, top, both };
/// Overlay switches.
struct Overlays {
  bool cells{true};       ///< The index's cells (structure nodes) and portal cells as boxes in the top view.
  bool frustum{true};     ///< The camera frustum in the top view.
  bool portals{true};     ///< Portal polygons (both views).
  bool bounds{false};     ///< Object bounding boxes.
  bool ghosts{true};      ///< Culled objects drawn in x-ray in the camera view.
  bool occluders{false};  ///< Boxes of the occluders the occlusion stage drew (both views).
  std::uint32_t cell_depth{5};  ///< Deepest structure level drawn by `cells` (root = 0).
};
/// Parses "cells,frustum,portals,occluders,bounds" (or "none"; ghosts stay on); throws
/// CLI::ValidationError.
[[nodiscard]] Overlays parse_overlays(const std::string& text);

/// Everything one picture shows.
struct VizFrame {
  const Scene* scene{nullptr};                       ///< Scene.
  const Culler* culler{nullptr};                     ///< Culler the results come from.
  std::span<const CullReason> objects;               ///< Per-object result.
  std::span<const CullReason> clusters;              ///< Per-cluster result (may be empty).
  const CullStats* stats{nullptr};                   ///< Counters of the frame.
  std::span<const float> occlusion_depth;            ///< Occlusion buffer (may be empty).
  int occlusion_width{0};                            ///< Its width.
  int occlusion_height{0};                           ///< Its height.
  std::span<const std::uint32_t> occluder_objects;   ///< Objects drawn as occluders (may be empty).
  std::span<const std::uint32_t> occluder_clusters;  ///< Clusters drawn as occluders (may be empty).
  Camera camera;                                     ///< The culled camera.
  Aabb bounds;                                       ///< Scene bounds.
  std::string title;                                 ///< First text line (scene, structure).
  std::vector<std::string> extra_lines;              ///< More text lines (e.g. validation).
};

/// Picture options.
struct VizOptions {
  int width{1280};                ///< Output pixels.
  int height{720};                ///< Output pixels.
  ViewMode view{ViewMode::both};  ///< Panels.
  Overlays overlays;              ///< Overlays.
  int samples{4};                 ///< 1 or 4 (anti-aliasing of the shaded views).
};

/// What drawing one picture cost, per view (`render --stats`).
struct VizReport {
  double camera_ms{0.0};   ///< Camera view: begin() to end() of its renderer.
  double top_ms{0.0};      ///< Bird's-eye view.
  double total_ms{0.0};    ///< The whole picture (views, insets, text, legend).
  RenderStats camera;      ///< Camera view's raster counters.
  RenderStats top;         ///< Bird's-eye view's raster counters.
  bool has_camera{false};  ///< The camera view was drawn.
  bool has_top{false};     ///< The bird's-eye view was drawn.
};

/// Renderers and panel buffers kept from one picture to the next (a flight's frames): after the
/// first frame nothing is allocated and the renderers' bins are already grown.
struct VizScratch {
  std::unique_ptr<Renderer> camera_renderer;  ///< Camera view's renderer.
  std::unique_ptr<Renderer> top_renderer;     ///< Bird's-eye view's renderer.
  Framebuffer camera_panel;                   ///< Camera view's colour and depth.
  Framebuffer top_panel;                      ///< Bird's-eye view's colour and depth.
  int camera_samples{0};                      ///< Samples camera_renderer was made for.
  int top_samples{0};                         ///< Samples top_renderer was made for.
};

/// Colour of a cull reason (visible: neutral grey-green).
[[nodiscard]] glm::vec4 reason_color(CullReason reason);
/// Renders the composed picture into a new framebuffer of options.width x options.height.
/// Throws std::runtime_error when the rasterizer refuses a draw (message names the status).
/// `scratch` (optional) carries renderers and buffers over to the next call.
[[nodiscard]] Framebuffer render_visualisation(const VizFrame& frame, const VizOptions& options,
                                               VizReport* report = nullptr, VizScratch* scratch = nullptr);
/// The panel size the culled camera should use for a picture (aspect of the camera panel).
[[nodiscard]] glm::ivec2 camera_panel_size(const VizOptions& options);

/// Per-stage counters as JSON: {"stages": {...}, "objects_visible", ...} (docs/cli.md).
[[nodiscard]] nlohmann::json stats_json(const CullStats& stats);

}  // namespace cullkit::cli
