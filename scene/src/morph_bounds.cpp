// Morph target bounds: a morphed vertex base + sum_k w_k d_k is linear in each weight, so over the
// weight box [lo_k, hi_k] each coordinate reaches its extremes at the box's corners, and since
// the targets add independently, per target and axis at min/max(lo_k d, hi_k d). The box below is
// therefore the exact per-axis enclosure of the vertex over every allowed weight combination.
#include <cullkit/scene/animation.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cullkit {

Aabb morph_vertex_box(const glm::vec3& base, std::span<const glm::vec3> deltas_of_vertex,
                      std::span<const float> lo, std::span<const float> hi) noexcept {
  glm::dvec3 mn(base), mx(base);
  const std::size_t k_count = std::min({deltas_of_vertex.size(), lo.size(), hi.size()});
  for (std::size_t k = 0; k < k_count; ++k) {
    const glm::dvec3 d(deltas_of_vertex[k]);
    const glm::dvec3 a = d * static_cast<double>(lo[k]), b = d * static_cast<double>(hi[k]);
    mn += glm::min(a, b);
    mx += glm::max(a, b);
  }
  // Outward rounding: the float box contains the double one.
  constexpr float inf = std::numeric_limits<float>::infinity();
  Aabb box;
  for (int c = 0; c < 3; ++c) {
    box.min[c] = std::nextafter(static_cast<float>(mn[c]), -inf);
    box.max[c] = std::nextafter(static_cast<float>(mx[c]), inf);
  }
  return box;
}

}  // namespace cullkit
