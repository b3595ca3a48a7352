// Default cameras, scene cameras and the float-representability check (view_camera.hpp).
#include "view_camera.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace cullkit::cli {
namespace {

constexpr float kDegrees = 180.0f / std::numbers::pi_v<float>;

// "gltf:0 'front', gltf:1 'top'" (at most 8), or "none" for a file without cameras.
std::string camera_list(const Scene& scene, const GltfNodeMap& nodes) {
  if (scene.cameras.empty()) return "none";
  std::string out;
  for (std::size_t i = 0; i < scene.cameras.size() && i < 8; ++i) {
    if (!out.empty()) out += ", ";
    const std::int64_t g = nodes.camera_index(scene.cameras[i].node);
    out += (g >= 0 ? "gltf:" + std::to_string(g) + " " : std::string()) + "'" + scene.cameras[i].name + "'";
  }
  if (scene.cameras.size() > 8) out += ", ...";
  return out;
}

// Throws when the frustum's corners (what the culler's planes and the pictures' outlines come
// from) do not come out finite and distinct in float: a camera too far from the scene for its
// near/far ratio, or a field of view too narrow.
void check_representable(const Camera& cam, const Aabb& bounds, bool given, const std::string& source) {
  const glm::mat4 vp = cam.view_projection();
  bool ok = std::isfinite(cam.near_distance()) && cam.near_distance() > 0.0f;
  for (int c = 0; c < 4 && ok; ++c) {
    for (int r = 0; r < 4; ++r) ok = ok && std::isfinite(vp[c][r]);
  }
  const glm::mat4 inv = glm::inverse(vp);
  const float zn = ndc_z_min(cam.depth_convention());
  std::array<glm::vec3, 4> near_corner{};
  for (int k = 0; k < 4 && ok; ++k) {
    const glm::vec4 p = inv * glm::vec4((k & 1) ? 1.0f : -1.0f, (k & 2) ? 1.0f : -1.0f, zn, 1.0f);
    near_corner[static_cast<std::size_t>(k)] = glm::vec3(p) / p.w;
    const glm::vec3& q = near_corner[static_cast<std::size_t>(k)];
    ok = std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z);
  }
  ok = ok && near_corner[0] != near_corner[3] && near_corner[1] != near_corner[2];
  if (ok) return;
  const float distance = bounds.empty() ? 0.0f : std::sqrt(distance_squared(bounds, cam.eye()));
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "the view is not representable in float (eye %g from the scene, near %g, far %g): move the "
                "eye closer or widen fovy",
                static_cast<double>(distance), static_cast<double>(cam.near_distance()),
                static_cast<double>(cam.far_distance()));
  if (given) throw CLI::ValidationError("--camera", buf);
  throw std::runtime_error(source + ": default camera: " + buf);  // the scene itself is beyond float
}

}  // namespace

CameraSpec framing_camera(const Aabb& bounds) {
  CameraSpec spec;
  const glm::vec3 c = bounds.empty() ? glm::vec3(0.0f) : bounds.center();
  const float radius = bounds.empty() ? 1.0f : std::max(glm::length(bounds.half_extents()), 1e-3f);
  const glm::vec3 dir = glm::normalize(glm::vec3(0.9f, 0.75f, 1.1f));
  const float dist = radius / std::sin(0.5f * spec.fovy_degrees / kDegrees) * 1.02f;
  spec.eye = c + dir * dist;
  spec.target = c;
  return spec;
}

CameraSpec inside_camera(const Scene& scene, const Aabb& bounds) {
  CameraSpec spec;
  spec.fovy_degrees = 60.0f;
  if (!scene.cells.empty()) {
    // Stand in the first room, looking towards the centre of the scene.
    const Aabb& room = scene.cells.front().bounds;
    spec.eye = glm::vec3(room.center().x, room.min.y + std::min(1.6f, 0.55f * (room.max.y - room.min.y)),
                         room.center().z);
    spec.target = glm::vec3(bounds.center().x, spec.eye.y, bounds.center().z);
    if (glm::length(spec.target - spec.eye) < 1e-3f) spec.target = spec.eye + glm::vec3(1, 0, 0);
    spec.fovy_degrees = 75.0f;
    return spec;
  }
  const glm::vec3 c = bounds.center();
  const glm::vec3 h = bounds.half_extents();
  const float height = bounds.max.y - bounds.min.y;
  spec.eye = glm::vec3(c.x - 0.55f * h.x, bounds.min.y + 0.45f * height, c.z + 0.5f * h.z);
  spec.target = glm::vec3(c.x + 0.25f * h.x, bounds.min.y + 0.1f * height, c.z - 0.2f * h.z);
  return spec;
}

Camera make_camera(const CameraSpec& spec, float aspect, const Aabb& bounds) {
  Camera cam = Camera::look_at(spec.eye, spec.target, spec.up);
  float far = 1000.0f;
  float outside = 0.0f;  // distance from the eye to the scene's box (0 inside)
  if (!bounds.empty()) {
    outside = std::sqrt(distance_squared(bounds, spec.eye));
    far = std::max((outside + 2.0f * glm::length(bounds.half_extents())) * 1.02f, 1.0f);
  }
  // Near at 2e-5 of far within [0.02, 0.5] m, or half the way to the scene when the eye is
  // outside it (nothing is nearer): far/near stays small, so the near and far planes the culler
  // extracts from P * V keep their precision for distant and huge scenes.
  const float near = std::max(std::clamp(far * 2e-5f, 0.02f, 0.5f), 0.5f * outside);
  cam.set_perspective(spec.fovy_degrees / kDegrees, aspect, near, far);
  return cam;
}

const CameraDesc& find_scene_camera(const CameraChoice& choice, const std::string& source, const Scene& scene,
                                    const GltfNodeMap& nodes) {
  for (const CameraDesc& d : scene.cameras) {
    if (choice.kind == CameraChoice::Kind::name && d.name == choice.name) return d;
    if (choice.kind == CameraChoice::Kind::gltf_index &&
        nodes.camera_index(d.node) == static_cast<std::int64_t>(choice.index)) {
      return d;
    }
  }
  const std::string what = choice.kind == CameraChoice::Kind::name ? "'" + choice.name + "'"
                                                                   : "gltf:" + std::to_string(choice.index);
  throw CLI::ValidationError("--camera", source + " has no camera " + what + " (its cameras: " +
                                             camera_list(scene, nodes) + "; or give eye=X,Y,Z:target=X,Y,Z)");
}

ViewCamera resolve_camera(const CameraChoice& choice, const CameraSpec& fallback, const std::string& source,
                          const Scene& scene, const Aabb& bounds, float aspect) {
  ViewCamera out;
  if (choice.kind == CameraChoice::Kind::default_view || choice.kind == CameraChoice::Kind::spec) {
    out.pose = choice.kind == CameraChoice::Kind::spec ? choice.spec : fallback;
    out.label = choice.kind == CameraChoice::Kind::spec ? "spec" : "default";
    out.camera = make_camera(out.pose, aspect, bounds);
    check_representable(out.camera, bounds, choice.kind == CameraChoice::Kind::spec, source);
    return out;
  }
  const GltfNodeMap nodes(source, scene);
  const CameraDesc& desc = find_scene_camera(choice, source, scene, nodes);
  out.camera = Camera::from_desc(desc, scene.graph.world(desc.node), aspect);
  const glm::mat4 to_world = out.camera.camera_to_world();
  out.pose.eye = out.camera.eye();
  out.pose.target = out.pose.eye + out.camera.forward();
  out.pose.up = glm::normalize(glm::vec3(to_world[1]));
  out.pose.fovy_degrees = desc.kind == CameraDesc::Kind::perspective ? desc.yfov * kDegrees : 0.0f;
  const std::int64_t g = nodes.camera_index(desc.node);
  out.label = (g >= 0 ? "gltf:" + std::to_string(g) + " " : std::string()) + desc.name;
  check_representable(out.camera, bounds, true, source);
  return out;
}

}  // namespace cullkit::cli
