// Inner-conservative occluder depth (see conservative_depth.hpp for the contract).
#include <cullkit/raster/conservative_depth.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cullkit {

void clear_conservative_depth(std::span<float> depth) noexcept {
  std::fill(depth.begin(), depth.end(), std::numeric_limits<float>::infinity());
}

ConservativeDepthStats draw_conservative_depth(const glm::mat4& clip_from_model,
                                               std::span<const glm::vec3> positions,
                                               std::span<const std::uint32_t> indices, int width, int height,
                                               std::span<float> depth, float min_w) noexcept {
  ConservativeDepthStats st;
  if (width <= 0 || height <= 0 ||
      depth.size() < static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
    return st;
  }
  const double W = width, H = height;
  const std::size_t vcount = positions.size();
  for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
    ++st.triangles;
    const std::uint32_t i0 = indices[t], i1 = indices[t + 1], i2 = indices[t + 2];
    if (i0 >= vcount || i1 >= vcount || i2 >= vcount) {
      ++st.triangles_degenerate;
      continue;
    }
    double sx[3], sy[3], iw[3];
    bool near = false, bad = false;
    const std::uint32_t ids[3] = {i0, i1, i2};
    for (int k = 0; k < 3; ++k) {
      const glm::vec4 c = clip_from_model * glm::vec4(positions[ids[k]], 1.0f);
      if (!std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.w)) bad = true;
      if (!(c.w > min_w) || !(c.w > 0.0f)) near = true;
      const double w = c.w;
      sx[k] = (static_cast<double>(c.x) / w + 1.0) * 0.5 * W;
      sy[k] = (1.0 - static_cast<double>(c.y) / w) * 0.5 * H;
      iw[k] = 1.0 / w;
    }
    if (bad) {
      ++st.triangles_degenerate;
      continue;
    }
    if (near) {
      ++st.triangles_near;  // skipping an occluder is always conservative
      continue;
    }
    double area = (sx[1] - sx[0]) * (sy[2] - sy[0]) - (sy[1] - sy[0]) * (sx[2] - sx[0]);
    if (area < 0.0) {
      std::swap(sx[1], sx[2]), std::swap(sy[1], sy[2]), std::swap(iw[1], iw[2]);
      area = -area;
    }
    double extent = W + H;
    for (int k = 0; k < 3; ++k) extent = std::max({extent, std::fabs(sx[k]), std::fabs(sy[k])});
    // Rounding bound of a double edge function with these coordinates (generous).
    const double eps = 1e-12 * extent * extent;
    if (!(area > 4.0 * eps) || !std::isfinite(area)) {
      ++st.triangles_degenerate;
      continue;
    }
    const double xmin = std::min({sx[0], sx[1], sx[2]}), xmax = std::max({sx[0], sx[1], sx[2]});
    const double ymin = std::min({sy[0], sy[1], sy[2]}), ymax = std::max({sy[0], sy[1], sy[2]});
    // Only pixels whose square lies inside the triangle's box can be fully covered.
    const int px0 = static_cast<int>(std::max(0.0, std::ceil(xmin)));
    const int py0 = static_cast<int>(std::max(0.0, std::ceil(ymin)));
    const int px1 = static_cast<int>(std::min(W, std::floor(xmax))) - 1;
    const int py1 = static_cast<int>(std::min(H, std::floor(ymax))) - 1;
    if (px1 < px0 || py1 < py0) continue;
    // Edge e_k is opposite vertex k: E_k(p) = cross(v_{k+2} - v_{k+1}, p - v_{k+1}) >= 0 inside.
    double ax[3], ay[3], ac[3];
    for (int k = 0; k < 3; ++k) {
      const int a = (k + 1) % 3, b = (k + 2) % 3;
      ax[k] = -(sy[b] - sy[a]);
      ay[k] = sx[b] - sx[a];
      ac[k] = -(ax[k] * sx[a] + ay[k] * sy[a]);
    }
    const double inv_area = 1.0 / area;
    for (int y = py0; y <= py1; ++y) {
      for (int x = px0; x <= px1; ++x) {
        double min_iw = std::numeric_limits<double>::infinity();
        bool covered = true;
        for (int corner = 0; corner < 4 && covered; ++corner) {
          const double cx = x + (corner & 1), cy = y + (corner >> 1);
          double e[3];
          for (int k = 0; k < 3; ++k) {
            e[k] = ax[k] * cx + ay[k] * cy + ac[k];
            if (e[k] < eps) covered = false;
          }
          // Barycentric 1/w (affine in screen space); stays within the vertices' range.
          min_iw = std::min(min_iw, (e[0] * iw[0] + e[1] * iw[1] + e[2] * iw[2]) * inv_area);
        }
        if (!covered || !(min_iw > 0.0)) continue;
        const float farthest = static_cast<float>((1.0 / min_iw) * (1.0 + 1e-6));
        float& d = depth[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                         static_cast<std::size_t>(x)];
        if (farthest < d) {
          d = farthest;
          ++st.pixels_written;
        }
      }
    }
  }
  return st;
}

}  // namespace cullkit
