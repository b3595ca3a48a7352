#pragma once
// Test support (not installed): the brute-force reference the culler tests hold every structure
// to: a box with a point strictly inside the view volume must never be culled.
#include <cullkit/culling/view.hpp>
#include <cullkit/scene/aabb.hpp>
#include <cullkit/scene/depth_convention.hpp>

#include <glm/glm.hpp>

#include <cmath>

namespace cullkit::test {

/// True when a point of a 5 x 5 x 5 lattice of `box` (its corners and centre included) lies
/// strictly inside the clip volume of `view`, with a margin of 0.1% of w against rounding: the
/// box then intersects the view volume. False for an empty box.
inline bool box_definitely_visible(const View& view, const Aabb& box) {
  if (box.empty()) return false;
  const float zmin = ndc_z_min(view.depth);
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      for (int k = 0; k < 5; ++k) {
        const glm::vec3 t(float(i) / 4.0f, float(j) / 4.0f, float(k) / 4.0f);
        const glm::vec3 p = box.min + t * (box.max - box.min);
        const glm::vec4 c = view.view_projection * glm::vec4(p, 1.0f);
        if (!(c.w > 0.0f)) continue;
        const float m = 0.999f * c.w;
        if (std::fabs(c.x) < m && std::fabs(c.y) < m && c.z < m && c.z > zmin * m) return true;
      }
    }
  }
  return false;
}

}  // namespace cullkit::test
