// Local transforms: T * R * S built directly (no chain of 4x4 products).
#include <cullkit/scene/transform.hpp>

namespace cullkit {

glm::mat4 LocalTransform::to_matrix() const noexcept {
  if (use_matrix) return matrix;
  const glm::mat3 r = glm::mat3_cast(rotation);
  glm::mat4 m(1.0f);
  m[0] = glm::vec4(r[0] * scale.x, 0.0f);
  m[1] = glm::vec4(r[1] * scale.y, 0.0f);
  m[2] = glm::vec4(r[2] * scale.z, 0.0f);
  m[3] = glm::vec4(translation, 1.0f);
  return m;
}

LocalTransform LocalTransform::from_matrix(const glm::mat4& m) noexcept {
  LocalTransform t;
  t.matrix = m;
  t.use_matrix = true;
  return t;
}

LocalTransform LocalTransform::from_trs(const glm::vec3& t, const glm::quat& r, const glm::vec3& s) noexcept {
  LocalTransform l;
  l.translation = t;
  l.rotation = r;
  l.scale = s;
  return l;
}

}  // namespace cullkit
