#pragma once
// Test and benchmark support (not installed): a ready-made FrustumVisitor that classifies against
// a caller-given set of up to 32 planes (plane masking included) and appends the ids it is given
// to a caller-owned buffer. The culling module builds its own visitors the same way; tests use
// this one against brute force.
#include <cullkit/scene/obb.hpp>
#include <cullkit/scene/plane.hpp>
#include <cullkit/spatial/query.hpp>

#include <glm/glm.hpp>

#include <cmath>
#include <span>

namespace cullkit {

/// Classifies a box against the planes whose bit is set in `mask` (inside = positive half-space).
/// Per plane: d = n.c + D, r = |n|.e (c, e = box centre and half extents); outside when d + r < 0,
/// inside when d - r >= 0 (exact up to rounding; conservative in the sense that only a box that
/// is entirely behind one plane is reported outside, the box may still be outside the
/// intersection of several planes). Bits of planes the box is fully inside are cleared.
[[nodiscard]] inline NodeClassification classify_planes(std::span<const Plane> planes, const Aabb& box,
                                                        PlaneMask mask) noexcept {
  const glm::vec3 c = box.center();
  const glm::vec3 e = box.half_extents();
  const std::size_t n = planes.size() < 32 ? planes.size() : 32;
  for (std::size_t i = 0; i < n; ++i) {
    const PlaneMask bit = PlaneMask{1} << i;
    if ((mask & bit) == 0) continue;
    const Plane& p = planes[i];
    const float d = glm::dot(p.normal, c) + p.d;
    const float r = glm::dot(glm::abs(p.normal), e);
    if (d + r < 0.0f) return {Containment::outside, mask};
    if (d - r >= 0.0f) mask &= ~bit;
  }
  const PlaneMask used = n == 32 ? all_planes : ((PlaneMask{1} << n) - 1u);
  return {(mask & used) == 0 ? Containment::inside : Containment::intersecting, mask};
}

/// Same rule for a sphere (planes with unit normals: d = n.c + D compared with the radius).
[[nodiscard]] inline NodeClassification classify_planes(std::span<const Plane> planes, const Sphere& s,
                                                        PlaneMask mask) noexcept {
  const std::size_t n = planes.size() < 32 ? planes.size() : 32;
  for (std::size_t i = 0; i < n; ++i) {
    const PlaneMask bit = PlaneMask{1} << i;
    if ((mask & bit) == 0) continue;
    const float d = (glm::dot(planes[i].normal, s.center) + planes[i].d) / glm::length(planes[i].normal);
    if (d + s.radius < 0.0f) return {Containment::outside, mask};
    if (d - s.radius >= 0.0f) mask &= ~bit;
  }
  const PlaneMask used = n == 32 ? all_planes : ((PlaneMask{1} << n) - 1u);
  return {(mask & used) == 0 ? Containment::inside : Containment::intersecting, mask};
}

/// Same rule for an oriented box (projected radius r = sum_k |n.axis_k| h_k).
[[nodiscard]] inline NodeClassification classify_planes(std::span<const Plane> planes, const Obb& b,
                                                        PlaneMask mask) noexcept {
  const std::size_t n = planes.size() < 32 ? planes.size() : 32;
  for (std::size_t i = 0; i < n; ++i) {
    const PlaneMask bit = PlaneMask{1} << i;
    if ((mask & bit) == 0) continue;
    const glm::vec3& nn = planes[i].normal;
    const float d = glm::dot(nn, b.center) + planes[i].d;
    const float r = std::abs(glm::dot(nn, b.axes[0])) * b.half_extents.x +
                    std::abs(glm::dot(nn, b.axes[1])) * b.half_extents.y +
                    std::abs(glm::dot(nn, b.axes[2])) * b.half_extents.z;
    if (d + r < 0.0f) return {Containment::outside, mask};
    if (d - r >= 0.0f) mask &= ~bit;
  }
  const PlaneMask used = n == 32 ? all_planes : ((PlaneMask{1} << n) - 1u);
  return {(mask & used) == 0 ? Containment::inside : Containment::intersecting, mask};
}

/// FrustumVisitor over a plane set that appends emitted ids to a caller-owned buffer. Stops
/// writing when the buffer is full and counts what did not fit in `overflow`.
struct PlaneSetCollector {
  std::span<const Plane> planes;   ///< Up to 32 planes, inside = positive half-space.
  std::span<PrimitiveId> out;      ///< Caller-owned output.
  std::size_t count{0};            ///< Ids written to out.
  std::size_t overflow{0};         ///< Ids that did not fit.
  std::size_t node_tests{0};       ///< Node classifications performed (for statistics).
  std::size_t primitive_tests{0};  ///< Primitive classifications performed.

  /// Node test (any bounds type classify_planes accepts).
  template <class B>
  NodeClassification classify_node(NodeIndex, const B& bounds, PlaneMask mask) noexcept {
    ++node_tests;
    return classify_planes(planes, bounds, mask);
  }
  /// Primitive test.
  template <class B>
  NodeClassification classify_primitive(PrimitiveId, const B& bounds, PlaneMask mask) noexcept {
    ++primitive_tests;
    return classify_planes(planes, bounds, mask);
  }
  /// Appends an id.
  void emit(PrimitiveId id, Containment) noexcept {
    if (count < out.size()) {
      out[count++] = id;
    } else {
      ++overflow;
    }
  }
};

}  // namespace cullkit
