// Camera matrices (gluLookAt-style look-at, OpenGL-style perspective and orthographic
// projections) and the viewport map.
#include <cullkit/raster/camera.hpp>

#include <cmath>
#include <limits>

namespace cullkit {

glm::mat4 look_at_matrix(const glm::vec3& eye, const glm::vec3& target, const glm::vec3& up) noexcept {
  const glm::vec3 d = glm::normalize(target - eye);
  const glm::vec3 r = glm::normalize(glm::cross(d, up));
  // The notes write u = d x r, which points down; the standard right-handed basis needs r x d.
  const glm::vec3 u = glm::cross(r, d);
  glm::mat4 m(1.0f);  // column-major: m[col][row]
  m[0][0] = r.x, m[1][0] = r.y, m[2][0] = r.z, m[3][0] = -glm::dot(r, eye);
  m[0][1] = u.x, m[1][1] = u.y, m[2][1] = u.z, m[3][1] = -glm::dot(u, eye);
  m[0][2] = -d.x, m[1][2] = -d.y, m[2][2] = -d.z, m[3][2] = glm::dot(d, eye);
  return m;
}

glm::mat4 frustum_matrix(float l, float r, float b, float t, float n, float f,
                         DepthConvention depth) noexcept {
  glm::mat4 m(0.0f);
  m[0][0] = 2.0f * n / (r - l);
  m[2][0] = (r + l) / (r - l);
  m[1][1] = 2.0f * n / (t - b);
  m[2][1] = (t + b) / (t - b);
  m[2][3] = -1.0f;  // w_clip = -z_view
  const bool infinite = std::isinf(f);
  if (depth == DepthConvention::standard) {
    // z_ndc = (f+n)/(f-n) - 2fn / ((f-n) d) with d = -z_view; infinite: 1 - 2n/d.
    m[2][2] = infinite ? -1.0f : -(f + n) / (f - n);
    m[3][2] = infinite ? -2.0f * n : -2.0f * f * n / (f - n);
  } else {
    // z_ndc = -n/(f-n) + fn / ((f-n) d); infinite: n / d.
    m[2][2] = infinite ? 0.0f : n / (f - n);
    m[3][2] = infinite ? n : f * n / (f - n);
  }
  return m;
}

glm::mat4 perspective_matrix(float fovy, float aspect, float n, float f, DepthConvention depth) noexcept {
  const float t = n * std::tan(0.5f * fovy);
  const float r = t * aspect;
  return frustum_matrix(-r, r, -t, t, n, f, depth);
}

glm::mat4 orthographic_matrix(float l, float r, float b, float t, float n, float f,
                              DepthConvention depth) noexcept {
  glm::mat4 m(1.0f);
  m[0][0] = 2.0f / (r - l);
  m[3][0] = -(r + l) / (r - l);
  m[1][1] = 2.0f / (t - b);
  m[3][1] = -(t + b) / (t - b);
  if (depth == DepthConvention::standard) {
    m[2][2] = -2.0f / (f - n);
    m[3][2] = -(f + n) / (f - n);
  } else {
    m[2][2] = 1.0f / (f - n);  // z_ndc = (z_view + f) / (f - n): near -> 1, far -> 0
    m[3][2] = f / (f - n);
  }
  return m;
}

glm::vec3 Viewport::to_screen(const glm::vec3& ndc) const noexcept {
  const float x = (ndc.x + 1.0f) * 0.5f * float(width);
  const float y = y_down ? (1.0f - ndc.y) * 0.5f * float(height) : (ndc.y + 1.0f) * 0.5f * float(height);
  return {x, y, ndc.z};
}

glm::vec2 Viewport::to_ndc(const glm::vec2& s) const noexcept {
  const float x = 2.0f * s.x / float(width) - 1.0f;
  const float y = y_down ? 1.0f - 2.0f * s.y / float(height) : 2.0f * s.y / float(height) - 1.0f;
  return {x, y};
}

glm::vec2 Viewport::pixel_centre_ndc(int i, int j) const noexcept {
  return to_ndc({float(i) + 0.5f, float(j) + 0.5f});
}

Camera::Camera() noexcept {
  set_perspective(1.5707963f, 1.0f, 0.1f, 1000.0f);
}

Camera Camera::look_at(const glm::vec3& eye, const glm::vec3& target, const glm::vec3& up) noexcept {
  Camera c;
  c.view_ = look_at_matrix(eye, target, up);
  return c;
}

Camera Camera::from_world(const glm::mat4& camera_to_world) noexcept {
  Camera c;
  c.view_ = glm::inverse(camera_to_world);
  return c;
}

Camera Camera::from_desc(const CameraDesc& desc, const glm::mat4& node_world, float viewport_aspect,
                         DepthConvention depth) noexcept {
  // glTF camera nodes may carry scale; the view uses the rigid part (normalised axes).
  glm::mat4 pose = node_world;
  for (int i = 0; i < 3; ++i) {
    const float len = glm::length(glm::vec3(pose[i]));
    if (len > 0.0f) pose[i] = pose[i] / len;
  }
  Camera c = from_world(pose);
  c.depth_ = depth;
  const float aspect = desc.aspect > 0.0f ? desc.aspect : viewport_aspect;
  const float n = desc.znear > 0.0f ? desc.znear : 0.01f;
  if (desc.kind == CameraDesc::Kind::orthographic) {
    const float f = std::isfinite(desc.zfar) && desc.zfar > n ? desc.zfar : n + 1000.0f;
    c.set_orthographic(-desc.xmag, desc.xmag, -desc.ymag, desc.ymag, n, f);
  } else {
    const float f = desc.zfar > n ? desc.zfar : std::numeric_limits<float>::infinity();
    c.set_perspective(desc.yfov, aspect, n, f);
  }
  return c;
}

Camera& Camera::set_perspective(float fovy, float aspect, float near, float far) noexcept {
  const float t = near * std::tan(0.5f * fovy);
  return set_frustum(-t * aspect, t * aspect, -t, t, near, far);
}

Camera& Camera::set_frustum(float l, float r, float b, float t, float near, float far) noexcept {
  l_ = l, r_ = r, b_ = b, t_ = t, n_ = near, f_ = far, ortho_ = false;
  rebuild();
  return *this;
}

Camera& Camera::set_orthographic(float l, float r, float b, float t, float near, float far) noexcept {
  l_ = l, r_ = r, b_ = b, t_ = t, n_ = near, f_ = far, ortho_ = true;
  rebuild();
  return *this;
}

Camera& Camera::set_depth_convention(DepthConvention depth) noexcept {
  depth_ = depth;
  rebuild();
  return *this;
}

Camera& Camera::set_view(const glm::mat4& world_to_view) noexcept {
  view_ = world_to_view;
  return *this;
}

void Camera::rebuild() noexcept {
  projection_ = ortho_ ? orthographic_matrix(l_, r_, b_, t_, n_, f_, depth_)
                       : frustum_matrix(l_, r_, b_, t_, n_, f_, depth_);
}

glm::mat4 Camera::camera_to_world() const noexcept {
  return glm::inverse(view_);
}

glm::vec3 Camera::eye() const noexcept {
  return glm::vec3(camera_to_world()[3]);
}

glm::vec3 Camera::forward() const noexcept {
  return glm::normalize(-glm::vec3(camera_to_world()[2]));
}

Ray Camera::ray_through_ndc(const glm::vec2& ndc) const noexcept {
  const glm::mat4 inv = camera_to_world();
  const float xv = l_ + (ndc.x + 1.0f) * 0.5f * (r_ - l_);
  const float yv = b_ + (ndc.y + 1.0f) * 0.5f * (t_ - b_);
  Ray ray;
  if (ortho_) {
    ray.origin = glm::vec3(inv * glm::vec4(xv, yv, 0.0f, 1.0f));
    ray.direction = glm::vec3(inv * glm::vec4(0.0f, 0.0f, -1.0f, 0.0f));
  } else {
    ray.origin = glm::vec3(inv[3]);
    ray.direction = glm::vec3(inv * glm::vec4(xv / n_, yv / n_, -1.0f, 0.0f));
  }
  ray.tmin = n_;
  ray.tmax = f_;
  return ray;
}

float Camera::view_depth_from_ndc(float z) const noexcept {
  const float n = n_, f = f_;
  const bool inf = std::isinf(f);
  if (ortho_) {
    return depth_ == DepthConvention::standard ? 0.5f * (z * (f - n) + (f + n)) : f - z * (f - n);
  }
  if (depth_ == DepthConvention::standard) {
    return inf ? 2.0f * n / (1.0f - z) : 2.0f * f * n / ((f + n) - z * (f - n));
  }
  return inf ? n / z : (f * n / (f - n)) / (z + n / (f - n));
}

}  // namespace cullkit
