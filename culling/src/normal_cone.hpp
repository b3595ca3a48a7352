#pragma once
// Normal-cone tests of a cluster (meshoptimizer's cone, Shirman and Abi-Ezzi 1993): whether every
// triangle of the cluster faces away from the viewer. Shared by the backface stage (single-sided
// closed primitives) and the occlusion stage's self-occlusion test (closed primitives of either
// sidedness, whose back faces their own front faces hide from outside).
#include <cullkit/culling/culler.hpp>

#include <glm/glm.hpp>

namespace cullkit::detail {

// Perspective form: every triangle faces away from `eye` when
// dot(normalize(apex - eye), axis) >= cutoff. A margin of 1e-3 absorbs rounding; a cone of half
// angle near 0 (cutoff >= 0.999, or 1 = cannot cull) never culls.
[[nodiscard]] inline bool cone_faces_away(const ClusterInfo& k, const glm::vec3& eye) noexcept {
  if (!(k.cone_cutoff < 0.999f)) return false;
  const glm::vec3 d = k.cone_apex - eye;
  const float len = glm::length(d);
  if (!(len > 0.0f)) return false;
  return glm::dot(d, k.cone_axis) >= (k.cone_cutoff + 1e-3f) * len;
}

// Orthographic form: with parallel view rays along unit `dir`, every triangle faces away when
// dot(dir, axis) >= cutoff (same margin).
[[nodiscard]] inline bool cone_faces_away_ortho(const ClusterInfo& k, const glm::vec3& dir) noexcept {
  if (!(k.cone_cutoff < 0.999f)) return false;
  return glm::dot(dir, k.cone_axis) >= k.cone_cutoff + 1e-3f;
}

}  // namespace cullkit::detail
