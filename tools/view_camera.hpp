#pragma once
// The camera a command looks through: the command's default view, an explicit `--camera`
// spec, or one of the scene file's own cameras (`--camera gltf:N`, `--camera NAME`), turned into
// a Camera with near and far fitted to the scene and checked to be representable in float.
#include "cli_parse.hpp"
#include "gltf_node_map.hpp"

#include <cullkit/raster/camera.hpp>
#include <cullkit/scene/scene.hpp>

#include <string>

namespace cullkit::cli {

/// A camera ready to cull and draw with, and its pose for reports.
struct ViewCamera {
  Camera camera;      ///< Projection and pose.
  CameraSpec pose;    ///< Eye, target (eye + unit forward for scene cameras), true up, fovy.
  std::string label;  ///< "default", "spec", or "gltf:N NAME" for a scene camera.
};

/// A view that frames the whole scene from above at three-quarters (the render default).
[[nodiscard]] CameraSpec framing_camera(const Aabb& bounds);
/// A view from inside the scene (demo default): elevated eye near one side looking across it,
/// so frustum and occlusion both have work; for scenes with cells, the eye sits in a room.
[[nodiscard]] CameraSpec inside_camera(const Scene& scene, const Aabb& bounds);
/// Camera for a spec and aspect, near and far fitted to the scene bounds (standard depth).
[[nodiscard]] Camera make_camera(const CameraSpec& spec, float aspect, const Aabb& bounds);

/// The scene camera `choice` names (Kind::gltf_index or Kind::name); throws
/// CLI::ValidationError naming the missing camera and listing the file's cameras.
[[nodiscard]] const CameraDesc& find_scene_camera(const CameraChoice& choice, const std::string& source,
                                                  const Scene& scene, const GltfNodeMap& nodes);
/// Resolves `choice` (`fallback` for Kind::default_view) at `aspect`; throws CLI::ValidationError
/// when the camera is missing or its frustum is not representable in float.
[[nodiscard]] ViewCamera resolve_camera(const CameraChoice& choice, const CameraSpec& fallback,
                                        const std::string& source, const Scene& scene, const Aabb& bounds,
                                        float aspect);

}  // namespace cullkit::cli
