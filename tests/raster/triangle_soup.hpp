#pragma once
// The span fills' adversarial triangle soup and their conservativeness check against exact
// geometry, shared by the per-pixel (test_occlusion_span_fill.cpp) and the coverage-mask buffer's
// tests (test_masked_occlusion_buffer.cpp).
#include "occlusion_exact.hpp"

#include <gtest/gtest.h>
#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace cullkit {

/// The near plane the soup's tests draw with.
inline constexpr float soup_near_w = 0.5f;

// Every covered pixel must be a square some single triangle covers at its four corners and its
// centre (the covered region beyond the near plane is convex, so the corners are enough), with
// the stored depth no nearer than that triangle's farthest corner (1/w is affine on screen). The
// stored value is 1 / (inverse depth) rounded to float, hence the 2^-22 allowance. Returns the
// covered pixel count.
template <class Buffer>
int expect_conservative(const Buffer& buf, const std::vector<glm::vec4>& tris) {
  const int W = buf.width(), H = buf.height();
  int covered = 0;
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const float d = buf.depth_at(x, y);
      if (d == std::numeric_limits<float>::infinity()) continue;
      ++covered;
      bool explained = false;
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t t = 0; t < tris.size() && !explained; t += 3) {
        double farthest = 0.0;
        for (const auto& s :
             {glm::dvec2(0, 0), glm::dvec2(1, 0), glm::dvec2(0, 1), glm::dvec2(1, 1), glm::dvec2(0.5, 0.5)}) {
          const double xn = (x + s.x) / W * 2.0 - 1.0, yn = 1.0 - (y + s.y) / H * 2.0;
          farthest = std::max(farthest, ray_hit_w(&tris[t], xn, yn, soup_near_w));
        }
        best = std::min(best, farthest);
        explained = farthest <= static_cast<double>(d) * (1.0 + 1.0 / 4194304.0);
      }
      if (!explained) {
        ADD_FAILURE() << "pixel " << x << "," << y << " of " << W << "x" << H << " stored " << d
                      << ", best triangle's farthest corner " << best;
        return covered;
      }
    }
  }
  return covered;
}

// Triangles of every kind on a width x height screen (see the file comment), 3 vertices each.
inline std::vector<glm::vec4> adversarial_soup(int count, int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const float fw = static_cast<float>(width), fh = static_cast<float>(height);
  std::vector<glm::vec4> tris;
  const auto to_clip = [&](float px, float py, float w) {
    return glm::vec4((2.0f * px / fw - 1.0f) * w, (1.0f - 2.0f * py / fh) * w, 0.5f * w, w);
  };
  for (int t = 0; t < count; ++t) {
    const float kind = u(rng);
    glm::vec4 c[3];
    float w[3];
    for (float& x : w) x = 0.5f + 9.5f * u(rng);
    if (kind < 0.15f) {
      // Axis-aligned right triangle with vertices on pixel corners (flat and vertical edges).
      const float x0 = std::floor(fw * u(rng)), y0 = std::floor(fh * u(rng));
      const float sx = std::floor(40.0f * (u(rng) - 0.5f)), sy = std::floor(40.0f * (u(rng) - 0.5f));
      c[0] = to_clip(x0, y0, w[0]), c[1] = to_clip(x0 + sx, y0, w[1]), c[2] = to_clip(x0, y0 + sy, w[2]);
    } else if (kind < 0.3f) {
      // Sliver: two vertices far apart, the third just off their line (under two pixels).
      const float x0 = fw * u(rng), y0 = fh * u(rng), x1 = fw * u(rng), y1 = fh * u(rng);
      const float len = std::hypot(x1 - x0, y1 - y0) + 1e-3f, off = 0.5f + 3.0f * u(rng);
      const float mx = 0.5f * (x0 + x1) - (y1 - y0) / len * off,
                  my = 0.5f * (y0 + y1) + (x1 - x0) / len * off;
      c[0] = to_clip(x0, y0, w[0]), c[1] = to_clip(x1, y1, w[1]), c[2] = to_clip(mx, my, w[2]);
    } else if (kind < 0.4f) {
      // Huge, reaching into the guard band or beyond it.
      const float reach = kind < 0.35f ? 4.0f : 60.0f;
      for (int k = 0; k < 3; ++k) {
        c[k] = to_clip(fw * (0.5f + reach * (u(rng) - 0.5f)), fh * (0.5f + reach * (u(rng) - 0.5f)), w[k]);
      }
    } else if (kind < 0.45f) {
      // Near-crossing: a vertex in front of the near plane (or behind the eye).
      for (int k = 0; k < 3; ++k) c[k] = to_clip(fw * u(rng), fh * u(rng), w[k]);
      c[0].w = -1.0f + 1.4f * u(rng);
    } else if (kind < 0.47f) {
      // Enormous clip coordinates, and non-finite ones.
      const float big = u(rng) < 0.5f ? 1e10f : 3e38f;
      c[0] = {-big, -big, 0.0f, w[0]}, c[1] = {big, -big, 0.0f, w[1]}, c[2] = {0.0f, big, 0.0f, w[2]};
      if (u(rng) < 0.3f)
        c[1].y =
            u(rng) < 0.5f ? std::numeric_limits<float>::quiet_NaN() : std::numeric_limits<float>::infinity();
    } else {
      // Ordinary: a centre on or near the screen, sizes from a pixel to a third of the screen.
      const float cx = fw * (1.2f * u(rng) - 0.1f), cy = fh * (1.2f * u(rng) - 0.1f);
      const float size = std::pow(fw / 3.0f, u(rng));
      for (int k = 0; k < 3; ++k) {
        const float a = 6.2831853f * (static_cast<float>(k) / 3.0f + 0.3f * u(rng));
        c[k] = to_clip(cx + size * std::cos(a), cy + size * std::sin(a), w[k]);
      }
    }
    tris.insert(tris.end(), {c[0], c[1], c[2]});
  }
  return tris;
}

// A triangle with |x|, |y| = big around the viewport at w = 2, then one with a NaN x and one
// with a NaN z (both to be rejected): 9 vertices.
inline std::vector<glm::vec4> huge_and_nan_triangles(float big) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  return {{-big, -big, 0, 2}, {big, -big, 0, 2}, {0, big, 0, 2}, {0, 0, 0, 1}, {nan, 0, 0, 1},
          {0, 1, 0, 1},       {0, 0, nan, 1},    {1, 0, 0, 1},   {0, 1, 0, 1}};
}

// Pixels of `buf` whose depth is not in [lo, hi).
template <class Buffer>
int pixels_outside_depth(const Buffer& buf, float lo, float hi) {
  int open = 0;
  for (int y = 0; y < buf.height(); ++y) {
    for (int x = 0; x < buf.width(); ++x) {
      const float d = buf.depth_at(x, y);
      open += !(d >= lo && d < hi);
    }
  }
  return open;
}

}  // namespace cullkit
