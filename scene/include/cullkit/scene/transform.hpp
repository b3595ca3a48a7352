#pragma once
// Local transforms of scene nodes: translation, rotation (unit quaternion), scale, or a matrix.
#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

namespace cullkit {

/// A node's transform relative to its parent. Matrix form wins when `use_matrix` is set
/// (glTF nodes give either a matrix or TRS).
struct LocalTransform {
  glm::vec3 translation{0.0f};                      ///< T.
  glm::quat rotation{1.0f, 0.0f, 0.0f, 0.0f};       ///< R (w, x, y, z), unit length.
  glm::vec3 scale{1.0f};                            ///< S.
  glm::mat4 matrix{1.0f};                           ///< Used instead of T*R*S when use_matrix.
  bool use_matrix{false};                           ///< Which form is in force.

  /// The matrix T * R * S (or `matrix`).
  [[nodiscard]] glm::mat4 to_matrix() const noexcept;
  /// A transform holding a matrix.
  [[nodiscard]] static LocalTransform from_matrix(const glm::mat4& m) noexcept;
  /// A transform from translation, rotation and scale.
  [[nodiscard]] static LocalTransform from_trs(const glm::vec3& t, const glm::quat& r, const glm::vec3& s) noexcept;
};

}  // namespace cullkit
