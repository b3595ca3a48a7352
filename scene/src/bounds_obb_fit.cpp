// Tight oriented boxes of point sets (obb_from_points).
#include <cullkit/scene/obb.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace cullkit {

namespace {

// Eigenvectors of a symmetric 3x3 matrix by cyclic Jacobi rotations (columns of the result).
glm::dmat3 symmetric_eigenvectors(glm::dmat3 a) {
  glm::dmat3 v(1.0);
  for (int sweep = 0; sweep < 32; ++sweep) {
    const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    const double diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
    if (off <= 1e-30 * diag || off == 0.0) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (a[p][q] == 0.0) continue;
        const double theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0);
        const double s = t * c;
        // A <- J^T A J with J the rotation in the (p, q) plane.
        for (int k = 0; k < 3; ++k) {
          const double akp = a[k][p];
          const double akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {
          const double apk = a[p][k];
          const double aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {
          const double vkp = v[p][k];
          const double vkq = v[q][k];
          v[p][k] = c * vkp - s * vkq;
          v[q][k] = s * vkp + c * vkq;
        }
      }
  }
  return v;
}

// Orthonormal right-handed float frame from any (nearly orthonormal) double frame.
glm::mat3 orthonormalize(const glm::dmat3& f) {
  glm::dvec3 x = glm::normalize(f[0]);
  glm::dvec3 y = f[1] - x * glm::dot(x, f[1]);
  if (glm::dot(y, y) < 1e-24)
    y = std::abs(x.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0), y -= x * glm::dot(x, y);
  y = glm::normalize(y);
  const glm::dvec3 z = glm::cross(x, y);
  return glm::mat3(glm::vec3(x), glm::vec3(y), glm::vec3(z));
}

// The box with the given axes that encloses every point. The half extents are measured with the
// same expression contains() uses, so every input point passes contains() exactly.
Obb fit_to_axes(std::span<const glm::vec3> points, const glm::mat3& axes) {
  glm::vec3 lo(std::numeric_limits<float>::infinity());
  glm::vec3 hi(-std::numeric_limits<float>::infinity());
  for (const glm::vec3& p : points) {
    const glm::vec3 q(glm::dot(p, axes[0]), glm::dot(p, axes[1]), glm::dot(p, axes[2]));
    lo = glm::min(lo, q);
    hi = glm::max(hi, q);
  }
  Obb box;
  box.axes = axes;
  const glm::vec3 mid = 0.5f * (lo + hi);
  box.center = axes * mid;
  glm::vec3 h(0.0f);
  for (const glm::vec3& p : points) {
    const glm::vec3 d = p - box.center;
    h = glm::max(h, glm::vec3(std::abs(glm::dot(d, axes[0])), std::abs(glm::dot(d, axes[1])),
                              std::abs(glm::dot(d, axes[2]))));
  }
  box.half_extents = h;
  return box;
}

glm::mat3 pca_axes(std::span<const glm::vec3> points) {
  glm::dvec3 mean(0.0);
  for (const glm::vec3& p : points) mean += glm::dvec3(p);
  mean /= static_cast<double>(points.size());
  glm::dmat3 cov(0.0);
  for (const glm::vec3& p : points) {
    const glm::dvec3 d = glm::dvec3(p) - mean;
    cov += glm::outerProduct(d, d);
  }
  return orthonormalize(symmetric_eigenvectors(cov));
}

}  // namespace

Obb obb_from_points(std::span<const glm::vec3> points) {
  if (points.empty()) return Obb{};
  for (const glm::vec3& p : points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      Obb bad;
      bad.center = glm::vec3(std::numeric_limits<float>::quiet_NaN());
      bad.half_extents = glm::vec3(std::numeric_limits<float>::quiet_NaN());
      return bad;
    }
  }
  Obb best = fit_to_axes(points, glm::mat3(1.0f));
  const Obb pca = fit_to_axes(points, pca_axes(points));
  if (pca.volume() < best.volume()) best = pca;
  return best;
}

}  // namespace cullkit
