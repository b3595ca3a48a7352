#pragma once
// Camera model of the reference notes (section 3.4): right-handed world, the camera looks down its
// local -z with +y up, projections map the view volume into NDC with x, y in [-1, 1].
//
// Depth conventions: DepthConvention (<cullkit/scene/depth_convention.hpp>), NDC z in [-1, 1]
// (standard) or [0, 1] (reversed-Z); in both, a far distance of +infinity gives the infinite-far
// limit of the matrix.
//
// Viewport map (Viewport): pixel (i, j) covers [i, i+1) x [j, j+1) in screen space and its centre
// is (i + 0.5, j + 0.5). x_s = (x_ndc + 1) * W / 2; with y_down (default, image rows top to
// bottom as in PNG) y_s = (1 - y_ndc) * H / 2, otherwise y_s = (y_ndc + 1) * H / 2.
#include <cullkit/scene/camera_desc.hpp>
#include <cullkit/scene/depth_convention.hpp>
#include <cullkit/scene/ray.hpp>

#include <glm/glm.hpp>

namespace cullkit {

/// World-to-view look-at matrix (as gluLookAt): r = normalize(d x up), u = r x d, the eye goes to the
/// origin and d = normalize(target - eye) to -z. Requires eye != target and up not parallel to d.
[[nodiscard]] glm::mat4 look_at_matrix(const glm::vec3& eye, const glm::vec3& target,
                                       const glm::vec3& up) noexcept;
/// Perspective frustum from near-plane extents l, r, b, t and distances 0 < n < f (f may be +inf).
[[nodiscard]] glm::mat4 frustum_matrix(float l, float r, float b, float t, float n, float f,
                                       DepthConvention depth = DepthConvention::standard) noexcept;
/// Symmetric perspective frustum: vertical field of view fovy (radians), aspect = width / height.
[[nodiscard]] glm::mat4 perspective_matrix(float fovy, float aspect, float n, float f,
                                           DepthConvention depth = DepthConvention::standard) noexcept;
/// Orthographic (parallel) projection of the box [l, r] x [b, t] x [-f, -n] in view space.
[[nodiscard]] glm::mat4 orthographic_matrix(float l, float r, float b, float t, float n, float f,
                                            DepthConvention depth = DepthConvention::standard) noexcept;

/// Map between NDC and screen (pixel) coordinates of a W x H image (see the file comment).
struct Viewport {
  int width{1};       ///< Pixels.
  int height{1};      ///< Pixels.
  bool y_down{true};  ///< Row 0 at the top (image convention) when true, at the bottom when false.

  /// Screen position of an NDC point (z passes through unchanged).
  [[nodiscard]] glm::vec3 to_screen(const glm::vec3& ndc) const noexcept;
  /// NDC x, y of a screen position (inverse of to_screen for x, y).
  [[nodiscard]] glm::vec2 to_ndc(const glm::vec2& screen) const noexcept;
  /// NDC x, y of the centre of pixel (i, j).
  [[nodiscard]] glm::vec2 pixel_centre_ndc(int i, int j) const noexcept;
  /// width / height.
  [[nodiscard]] float aspect() const noexcept { return float(width) / float(height); }
};

/// A camera: a view (pose) and a projection. Values are plain data; copy freely.
class Camera {
 public:
  /// Identity view at the origin looking down -z, 90 degree perspective, near 0.1, far 1000.
  Camera() noexcept;

  /// Camera at `eye` looking at `target` with `up` as the up hint (projection left as default).
  [[nodiscard]] static Camera look_at(const glm::vec3& eye, const glm::vec3& target,
                                      const glm::vec3& up) noexcept;
  /// Camera whose pose is a world matrix (camera-to-world; the camera looks down its local -z).
  [[nodiscard]] static Camera from_world(const glm::mat4& camera_to_world) noexcept;
  /// Camera of a scene CameraDesc on a node with world matrix `node_world`; `viewport_aspect` is
  /// used when desc.aspect == 0. glTF cameras map one-to-one (zfar = inf -> infinite far).
  [[nodiscard]] static Camera from_desc(const CameraDesc& desc, const glm::mat4& node_world,
                                        float viewport_aspect,
                                        DepthConvention depth = DepthConvention::standard) noexcept;

  /// Sets the symmetric perspective (fovy radians, aspect = w / h, 0 < near < far, far may be inf).
  Camera& set_perspective(float fovy, float aspect, float near, float far) noexcept;
  /// Sets a general perspective frustum from near-plane extents (the glFrustum matrix).
  Camera& set_frustum(float l, float r, float b, float t, float near, float far) noexcept;
  /// Sets an orthographic box (view space x in [l, r], y in [b, t], z in [-far, -near]).
  Camera& set_orthographic(float l, float r, float b, float t, float near, float far) noexcept;
  /// Selects standard or reversed-Z depth (rebuilds the projection).
  Camera& set_depth_convention(DepthConvention depth) noexcept;
  /// Sets the view matrix (world to view) directly.
  Camera& set_view(const glm::mat4& world_to_view) noexcept;

  /// World-to-view matrix.
  [[nodiscard]] const glm::mat4& view() const noexcept { return view_; }
  /// View-to-clip matrix.
  [[nodiscard]] const glm::mat4& projection() const noexcept { return projection_; }
  /// World-to-clip matrix (projection * view).
  [[nodiscard]] glm::mat4 view_projection() const noexcept { return projection_ * view_; }
  /// Camera-to-world matrix (inverse of view()).
  [[nodiscard]] glm::mat4 camera_to_world() const noexcept;
  /// Eye position in world space.
  [[nodiscard]] glm::vec3 eye() const noexcept;
  /// Unit viewing direction (camera -z) in world space.
  [[nodiscard]] glm::vec3 forward() const noexcept;
  /// Depth convention of the projection.
  [[nodiscard]] DepthConvention depth_convention() const noexcept { return depth_; }
  /// True for an orthographic projection.
  [[nodiscard]] bool orthographic() const noexcept { return ortho_; }
  /// Near distance (> 0 for perspective).
  [[nodiscard]] float near_distance() const noexcept { return n_; }
  /// Far distance (may be +inf for perspective).
  [[nodiscard]] float far_distance() const noexcept { return f_; }

  /// World-space ray through NDC (x, y): perspective rays start at the eye, orthographic rays on
  /// the plane z_view = 0; t measures view depth (-z_view), so t in [near, far] is the clip volume.
  [[nodiscard]] Ray ray_through_ndc(const glm::vec2& ndc) const noexcept;
  /// View depth (-z_view, > 0 in front) of NDC depth z_ndc under this projection.
  [[nodiscard]] float view_depth_from_ndc(float z_ndc) const noexcept;

 private:
  void rebuild() noexcept;
  glm::mat4 view_{1.0f};
  glm::mat4 projection_{1.0f};
  float l_{-0.1f}, r_{0.1f}, b_{-0.1f}, t_{0.1f}, n_{0.1f}, f_{1000.0f};
  bool ortho_{false};
  DepthConvention depth_{DepthConvention::standard};
};

}  // namespace cullkit
