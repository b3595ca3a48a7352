// View helpers.
#include <cullkit/culling/view.hpp>

#include <cmath>

namespace cullkit {

View make_view(const glm::mat4& view, const glm::mat4& projection, int width, int height,
               DepthConvention depth) noexcept {
  View v;
  v.view_projection = projection * view;
  v.eye = glm::vec3(glm::inverse(view)[3]);
  v.width = width;
  v.height = height;
  v.depth = depth;
  return v;
}

bool is_valid(const View& view) noexcept {
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) {
      if (!std::isfinite(view.view_projection[c][r])) return false;
    }
  }
  return std::isfinite(view.eye.x) && std::isfinite(view.eye.y) && std::isfinite(view.eye.z) &&
         view.width > 0 && view.height > 0;
}

}  // namespace cullkit
