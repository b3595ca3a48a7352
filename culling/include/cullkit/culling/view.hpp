#pragma once
// What the culler is given per frame: one camera as a view-projection matrix and an eye point.
#include <cullkit/culling/frustum.hpp>

#include <glm/glm.hpp>

namespace cullkit {

/// One camera for culling. The matrix maps world space to clip space (P * V, right-handed,
/// looking down -z as in OpenGL); `eye` is the camera position in world space (for
/// orthographic views, any point on the camera plane behind the near plane).
struct View {
  glm::mat4 view_projection{1.0f};                   ///< World -> clip (P * V).
  glm::vec3 eye{0.0f};                               ///< Camera position, world units.
  int width{256};                                    ///< Viewport width, pixels (> 0).
  int height{256};                                   ///< Viewport height, pixels (> 0).
  DepthConvention depth{DepthConvention::standard};  ///< Clip depth range of the matrix.
};

/// A View from separate view and projection matrices (eye taken from inverse(view)).
[[nodiscard]] View make_view(const glm::mat4& view, const glm::mat4& projection, int width, int height,
                             DepthConvention depth = DepthConvention::standard) noexcept;

/// True when every matrix entry and the eye are finite and the viewport is positive.
[[nodiscard]] bool is_valid(const View& view) noexcept;

}  // namespace cullkit
