// Oriented boxes: corners, merging, exact transformation, containment and the separating-axis
// overlap test. Construction from points and merging live in bounds_obb_fit.cpp.
#include <cullkit/scene/obb.hpp>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <limits>

namespace cullkit {

float Obb::volume() const noexcept {
  if (empty()) return 0.0f;
  return 8.0f * half_extents.x * half_extents.y * half_extents.z;
}

std::array<glm::vec3, 8> corners(const Obb& box) noexcept {
  std::array<glm::vec3, 8> out{};
  const glm::vec3 ex = box.axes[0] * box.half_extents.x;
  const glm::vec3 ey = box.axes[1] * box.half_extents.y;
  const glm::vec3 ez = box.axes[2] * box.half_extents.z;
  for (int i = 0; i < 8; ++i) {
    out[i] = box.center + ((i & 1) ? ex : -ex) + ((i & 2) ? ey : -ey) + ((i & 4) ? ez : -ez);
  }
  return out;
}

std::array<glm::vec3, 8> corners(const Aabb& box) noexcept {
  std::array<glm::vec3, 8> out{};
  for (int i = 0; i < 8; ++i) {
    out[i] = glm::vec3((i & 1) ? box.max.x : box.min.x, (i & 2) ? box.max.y : box.min.y,
                       (i & 4) ? box.max.z : box.min.z);
  }
  return out;
}

Obb obb_from_aabb(const Aabb& box) noexcept {
  if (box.empty()) return Obb{};
  // Half extents measured from the rounded centre with contains()'s own subtraction, so that every
  // corner of the box passes contains() exactly.
  const glm::vec3 c = box.center();
  return Obb{c, glm::mat3(1.0f), glm::max(box.max - c, c - box.min)};
}

namespace {

// Orthonormal right-handed frame whose first axis is along `first` and second in the plane of
// `first` and `second` (Gram-Schmidt); zero or parallel inputs get an arbitrary completion.
glm::mat3 frame_from(const glm::vec3& first, const glm::vec3& second) noexcept {
  glm::vec3 x = first;
  float lx = glm::length(x);
  x = lx > 0.0f ? x / lx : glm::vec3(1.0f, 0.0f, 0.0f);
  glm::vec3 y = second - x * glm::dot(x, second);
  float ly = glm::length(y);
  if (!(ly > 1e-6f * glm::length(second)) || !(ly > 0.0f)) {
    // Any direction perpendicular to x.
    y = std::abs(x.x) < 0.9f ? glm::vec3(1.0f, 0.0f, 0.0f) : glm::vec3(0.0f, 1.0f, 0.0f);
    y -= x * glm::dot(x, y);
    ly = glm::length(y);
  }
  y /= ly;
  return glm::mat3(x, y, glm::cross(x, y));
}

}  // namespace

Obb transform(const Obb& box, const glm::mat4& affine) noexcept {
  if (box.empty()) return box;
  const glm::mat3 m(affine);
  Obb out;
  out.center = glm::vec3(affine * glm::vec4(box.center, 1.0f));
  // The box maps to the parallelepiped centre + sum t_i e_i, |t_i| <= 1, with half edges e_i.
  const glm::vec3 e[3] = {m * (box.axes[0] * box.half_extents.x), m * (box.axes[1] * box.half_extents.y),
                          m * (box.axes[2] * box.half_extents.z)};
  // Frames from Gram-Schmidt in every edge order; each encloses the parallelepiped with half
  // extents sum_i |a_k . e_i|. Without shear (orthogonal e_i) every frame is exactly the image
  // box; with shear the smallest of the six is kept.
  static constexpr int kOrders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  float best_volume = std::numeric_limits<float>::infinity();
  for (const auto& order : kOrders) {
    const glm::mat3 f = frame_from(e[order[0]], e[order[1]]);
    glm::vec3 h;
    for (int k = 0; k < 3; ++k) {
      h[k] = std::abs(glm::dot(f[k], e[0])) + std::abs(glm::dot(f[k], e[1])) + std::abs(glm::dot(f[k], e[2]));
    }
    const float v = h.x * h.y * h.z;
    if (v < best_volume || best_volume == std::numeric_limits<float>::infinity()) {
      best_volume = v;
      out.axes = f;
      out.half_extents = h;
    }
  }
  // Rounding slack relative to the extents and to the centre's magnitude.
  const float centre_slack =
      (std::abs(out.center.x) + std::abs(out.center.y) + std::abs(out.center.z)) * (2.0f * FLT_EPSILON);
  out.half_extents += out.half_extents * (8.0f * FLT_EPSILON) + glm::vec3(centre_slack);
  if (glm::any(glm::isnan(out.half_extents)) || glm::any(glm::isnan(out.center))) {
    out.half_extents = glm::vec3(std::numeric_limits<float>::quiet_NaN());
  }
  return out;
}

bool contains(const Obb& box, const glm::vec3& p) noexcept {
  if (box.empty()) return false;
  const glm::vec3 d = p - box.center;
  return std::abs(glm::dot(d, box.axes[0])) <= box.half_extents.x &&
         std::abs(glm::dot(d, box.axes[1])) <= box.half_extents.y &&
         std::abs(glm::dot(d, box.axes[2])) <= box.half_extents.z;
}

bool overlaps(const Obb& a, const Obb& b) noexcept {
  if (a.empty() || b.empty()) return false;
  // Gottschalk et al. 1996 / Ericson 4.4.1: 15 candidate axes in a's frame.
  float r[3][3];
  float abs_r[3][3];
  // Near-parallel edges make the cross-product axes degenerate (near zero); the epsilon keeps
  // those tests from reporting a separation that arises only from rounding.
  constexpr float kEps = 1e-6f;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      r[i][j] = glm::dot(a.axes[i], b.axes[j]);
      abs_r[i][j] = std::abs(r[i][j]) + kEps;
    }
  const glm::vec3 d = b.center - a.center;
  const float t[3] = {glm::dot(d, a.axes[0]), glm::dot(d, a.axes[1]), glm::dot(d, a.axes[2])};
  const glm::vec3& ea = a.half_extents;
  const glm::vec3& eb = b.half_extents;
  // Scale-aware slack so that touching boxes (closed) count as overlapping despite rounding.
  const float slack = (glm::length(d) + ea.x + ea.y + ea.z + eb.x + eb.y + eb.z) * (8.0f * FLT_EPSILON);
  for (int i = 0; i < 3; ++i) {
    const float ra = ea[i];
    const float rb = eb[0] * abs_r[i][0] + eb[1] * abs_r[i][1] + eb[2] * abs_r[i][2];
    if (std::abs(t[i]) > ra + rb + slack) return false;
  }
  for (int j = 0; j < 3; ++j) {
    const float ra = ea[0] * abs_r[0][j] + ea[1] * abs_r[1][j] + ea[2] * abs_r[2][j];
    const float rb = eb[j];
    if (std::abs(t[0] * r[0][j] + t[1] * r[1][j] + t[2] * r[2][j]) > ra + rb + slack) return false;
  }
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3;
    const int i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3;
      const int j2 = (j + 2) % 3;
      // Axis a_i x b_j.
      const float ra = ea[i1] * abs_r[i2][j] + ea[i2] * abs_r[i1][j];
      const float rb = eb[j1] * abs_r[i][j2] + eb[j2] * abs_r[i][j1];
      const float dist = std::abs(t[i2] * r[i1][j] - t[i1] * r[i2][j]);
      if (dist > ra + rb + slack) return false;
    }
  }
  return true;
}

Aabb to_aabb(const Obb& box) noexcept {
  if (box.empty()) return Aabb{};
  glm::vec3 e(0.0f);
  for (int i = 0; i < 3; ++i) e += glm::abs(box.axes[i]) * box.half_extents[i];
  // Rounding slack so that every corner is inside the returned box.
  e += e * (4.0f * FLT_EPSILON) + glm::abs(box.center) * FLT_EPSILON;
  return Aabb{box.center - e, box.center + e};
}

}  // namespace cullkit
