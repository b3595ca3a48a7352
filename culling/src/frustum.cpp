// Frustum planes (Gribb-Hartmann) and conservative plane-set classification.
#include <cullkit/culling/frustum.hpp>

#include <cmath>

namespace cullkit {
namespace {

// Relative rounding slack of a plane test (see the header): distances within it are treated as
// "on the plane", so rounding can only make an answer `intersecting`.
constexpr float relative_slack = 1e-5f;

glm::vec4 row(const glm::mat4& m, int r) noexcept {
  // GLM is column-major: m[c][r].
  return {m[0][r], m[1][r], m[2][r], m[3][r]};
}

bool finite(const glm::mat4& m) noexcept {
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) {
      if (!std::isfinite(m[c][r])) return false;
    }
  }
  return true;
}

// Shared plane loop. `radius_of(plane)` gives the volume's projected radius on the plane normal,
// `centre` its centre.
template <typename RadiusFn>
Containment classify_impl(const PlaneSet& set, const glm::vec3& centre, RadiusFn radius_of, PlaneMask& mask,
                          CoherencyHint* hint) noexcept {
  if (hint != nullptr && *hint < set.count && (mask & (PlaneMask{1} << *hint)) != 0) {
    const auto i = static_cast<std::size_t>(*hint);
    const glm::vec4& p = set.planes[i];
    const float dist = glm::dot(glm::vec3(p), centre) + p.w;
    if (dist + radius_of(p) + set.slack[i] < 0.0f) return Containment::outside;
  }
  PlaneMask out_mask = mask;
  for (int k = 0; k < set.count; ++k) {
    const PlaneMask bit = PlaneMask{1} << k;
    if ((mask & bit) == 0) continue;
    const auto i = static_cast<std::size_t>(k);
    const glm::vec4& p = set.planes[i];
    const float dist = glm::dot(glm::vec3(p), centre) + p.w;
    const float r = radius_of(p);
    if (dist + r + set.slack[i] < 0.0f) {
      if (hint != nullptr) *hint = static_cast<CoherencyHint>(k);
      return Containment::outside;
    }
    if (dist - r - set.slack[i] >= 0.0f) out_mask &= ~bit;
  }
  mask = out_mask;
  return out_mask == 0 ? Containment::inside : Containment::intersecting;
}

}  // namespace

bool PlaneSet::add(const glm::vec4& plane) noexcept {
  if (count >= max_planes) return false;
  const float len = glm::length(glm::vec3(plane));
  if (!(len > 1e-12f) || !std::isfinite(len)) return false;
  const glm::vec4 p = plane / len;
  if (!std::isfinite(p.w)) return false;
  const auto i = static_cast<std::size_t>(count);
  planes[i] = p;
  slack[i] = relative_slack * (1.0f + std::fabs(p.w));
  ++count;
  return true;
}

PlaneSet frustum_from_matrix(const glm::mat4& m, DepthConvention depth, bool* ok) noexcept {
  PlaneSet set;
  if (!finite(m)) {
    if (ok != nullptr) *ok = false;
    return set;
  }
  const glm::vec4 r0 = row(m, 0), r1 = row(m, 1), r2 = row(m, 2), r3 = row(m, 3);
  bool good = true;
  good &= set.add(r3 + r0);  // left:   x >= -w
  good &= set.add(r3 - r0);  // right:  x <= w
  good &= set.add(r3 + r1);  // bottom: y >= -w
  good &= set.add(r3 - r1);  // top:    y <= w
  if (depth == DepthConvention::standard) {
    good &= set.add(r3 + r2);  // near: z >= -w
    (void)set.add(r3 - r2);    // far: z <= w (dropped when degenerate: infinite far)
  } else {
    good &= set.add(r3 - r2);  // near (reversed): z <= w
    (void)set.add(r2);         // far (reversed): z >= 0 (dropped for infinite far)
  }
  if (ok != nullptr) *ok = good;
  return set;
}

Containment classify(const PlaneSet& planes, const Sphere& sphere, PlaneMask& mask,
                     CoherencyHint* hint) noexcept {
  if (sphere.empty()) return Containment::outside;
  const float r = sphere.radius;
  return classify_impl(
      planes, sphere.center, [r](const glm::vec4&) { return r; }, mask, hint);
}

Containment classify(const PlaneSet& planes, const Aabb& box, PlaneMask& mask, CoherencyHint* hint) noexcept {
  if (box.empty()) return Containment::outside;
  const glm::vec3 e = box.half_extents();
  // |n| . e is the extent of the box along n: the distance from the centre to the p-/n-vertex.
  return classify_impl(
      planes, box.center(),
      [e](const glm::vec4& p) { return std::fabs(p.x) * e.x + std::fabs(p.y) * e.y + std::fabs(p.z) * e.z; },
      mask, hint);
}

Containment classify(const PlaneSet& planes, const Obb& box, PlaneMask& mask, CoherencyHint* hint) noexcept {
  if (box.empty()) return Containment::outside;
  const glm::mat3 a = box.axes;
  const glm::vec3 h = box.half_extents;
  return classify_impl(
      planes, box.center,
      [a, h](const glm::vec4& p) {
        const glm::vec3 n(p);
        return h.x * std::fabs(glm::dot(n, a[0])) + h.y * std::fabs(glm::dot(n, a[1])) +
               h.z * std::fabs(glm::dot(n, a[2]));
      },
      mask, hint);
}

Containment classify(const PlaneSet& planes, const Sphere& sphere) noexcept {
  PlaneMask m = planes.full_mask();
  return classify(planes, sphere, m, nullptr);
}
Containment classify(const PlaneSet& planes, const Aabb& box) noexcept {
  PlaneMask m = planes.full_mask();
  return classify(planes, box, m, nullptr);
}
Containment classify(const PlaneSet& planes, const Obb& box) noexcept {
  PlaneMask m = planes.full_mask();
  return classify(planes, box, m, nullptr);
}

bool contains(const PlaneSet& planes, const glm::vec3& p) noexcept {
  for (int i = 0; i < planes.count; ++i) {
    if (planes.distance(i, p) < -planes.slack[static_cast<std::size_t>(i)]) return false;
  }
  return true;
}

}  // namespace cullkit
