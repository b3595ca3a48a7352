#pragma once
// Test support (not installed): a perspective View looking from an eye along a direction, the
// camera the culling tests place by hand, and the random cameras of the motion tests.
#include <cullkit/culling/view.hpp>
#include <cullkit/raster/camera.hpp>
#include <cullkit/scene/aabb.hpp>

#include <glm/glm.hpp>

#include <cmath>
#include <random>

namespace cullkit {

/// A w x h view from `eye` along `dir`, vertical field of view 1 radian, near 0.1, the given far
/// distance; up is +y unless |dir.y| > 0.9 (then +x).
inline View look_view(const glm::vec3& eye, const glm::vec3& dir, int w, int h, float far) {
  const glm::vec3 up = std::fabs(dir.y) > 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
  View v = make_view(look_at_matrix(eye, eye + dir, up),
                     perspective_matrix(1.0f, float(w) / float(h), 0.1f, far), w, h);
  v.eye = eye;
  return v;
}

/// A random eye inside `bounds` (5 units up) and a unit view direction, drawn from `rng` in a fixed
/// order, with the bounds' diagonal plus one (a far distance that sees all of them).
struct RandomLook {
  glm::vec3 eye;
  glm::vec3 dir;
  float diag;
};
inline RandomLook random_look(std::mt19937& rng, const Aabb& bounds) {
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  const glm::vec3 ext = bounds.max - bounds.min;
  RandomLook r;
  r.eye = bounds.min + glm::vec3(u01(rng), u01(rng), u01(rng)) * ext + glm::vec3(0, 5, 0);
  glm::vec3 dir(u01(rng) * 2 - 1, u01(rng) * 0.8f - 0.5f, u01(rng) * 2 - 1);
  if (glm::length(dir) < 1e-3f) dir = glm::vec3(0, 0, -1);
  r.dir = glm::normalize(dir);
  r.diag = glm::length(ext) + 1.0f;
  return r;
}

/// A w x h perspective View of a RandomLook: up +y, vertical field of view `fovy` radians,
/// aspect w / h, the given near and far distances (eye from the view matrix, as make_view()).
inline View random_look_view(const RandomLook& l, float fovy, float near, float far, int w, int h) {
  return make_view(look_at_matrix(l.eye, l.eye + l.dir, glm::vec3(0, 1, 0)),
                   perspective_matrix(fovy, float(w) / float(h), near, far), w, h);
}

}  // namespace cullkit
