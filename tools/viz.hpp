#pragma once
// The culling visualisation shared by `render`, `bench --frames-out` and `demo`: option parsing
// (camera, stages, structures), default cameras, and the composed picture (camera view with
// culled objects ghosted by stage, bird's-eye view, occlusion insets, counters and legend).
#include <cullkit/culling/culler.hpp>
#include <cullkit/raster/camera.hpp>
#include <cullkit/raster/framebuffer.hpp>
#include <cullkit/scene/scene.hpp>

#include <nlohmann/json.hpp>

#include <optional>
#include <span>
#include <string>
#include <vector>

namespace cullkit::cli {

/// A camera given on the command line: eye=X,Y,Z:target=X,Y,Z[:up=X,Y,Z][:fovy=DEG].
struct CameraSpec {
  glm::vec3 eye{0.0f};                  ///< World position.
  glm::vec3 target{0.0f, 0.0f, -1.0f};  ///< Point looked at.
  glm::vec3 up{0.0f, 1.0f, 0.0f};       ///< Up hint.
  float fovy_degrees{60.0f};            ///< Vertical field of view.
};

/// Parses a camera spec; throws CLI::ValidationError (exit 2) naming the bad part.
[[nodiscard]] CameraSpec parse_camera(const std::string& text);
/// Parses "frustum,backface,portal,occlusion" (any subset, or "all", or "none"); throws
/// CLI::ValidationError.
[[nodiscard]] CullStage parse_stages(const std::string& text);
/// Comma list of stage names in pipeline order.
[[nodiscard]] std::string stages_to_string(CullStage stages);
/// Parses "all" or a comma list of structure names; throws CLI::ValidationError.
[[nodiscard]] std::vector<CullStructure> parse_structures(const std::string& text);

/// A view that frames the whole scene from above at three-quarters (the render default).
[[nodiscard]] CameraSpec framing_camera(const Aabb& bounds);
/// A view from inside the scene (demo default): elevated eye near one side looking across it,
/// so frustum and occlusion both have work; for scenes with cells, the eye sits in a room.
[[nodiscard]] CameraSpec inside_camera(const Scene& scene, const Aabb& bounds);
/// Camera for a spec and aspect, near and far fitted to the scene bounds (standard depth).
[[nodiscard]] Camera make_camera(const CameraSpec& spec, float aspect, const Aabb& bounds);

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

/// Colour of a cull reason (visible: neutral grey-green).
[[nodiscard]] glm::vec4 reason_color(CullReason reason);
/// Renders the composed picture into a new framebuffer of options.width x options.height.
/// Throws std::runtime_error when the rasterizer refuses a draw (message names the status).
[[nodiscard]] Framebuffer render_visualisation(const VizFrame& frame, const VizOptions& options);
/// The panel size the culled camera should use for a picture (aspect of the camera panel).
[[nodiscard]] glm::ivec2 camera_panel_size(const VizOptions& options);

/// Per-stage counters as JSON: {"stages": {...}, "objects_visible", ...} (docs/cli.md).
[[nodiscard]] nlohmann::json stats_json(const CullStats& stats);

}  // namespace cullkit::cli
