#pragma once
// Test support (not installed): a perspective View looking from an eye along a direction, the
// camera the culling tests place by hand.
#include <cullkit/culling/view.hpp>
#include <cullkit/raster/camera.hpp>

#include <glm/glm.hpp>

#include <cmath>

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

}  // namespace cullkit
