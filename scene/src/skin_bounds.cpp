// Bounds and positions of linear-blend skinned meshes (docs/animation.md, "Skin bounds").
//
// A skinned vertex is p = sum_i w_i M_i m, with M_i = world(joint_i) * inverse_bind_i, weights
// w_i >= 0 summing to 1 and m the (morphed) mesh-space position. Each M_i m lies in M_i B_i, B_i
// being joint i's box over the vertices it influences (each vertex by its morph box, so m in B_i
// for every allowed weight combination), hence in the AABB of M_i B_i; p is a convex combination
// of such points, and the union U of those AABBs is a box, hence convex, so p lies in U. The box
// of M B is computed exactly (centre and |M| times half extents) in double and rounded outward.
#include <cullkit/scene/animation.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cullkit {

namespace {

glm::dmat4 skin_matrix(const Skin& skin, std::size_t j, const SceneGraph& graph) noexcept {
  return glm::dmat4(graph.world(skin.joints[j])) * glm::dmat4(skin.inverse_bind[j]);
}

}  // namespace

Aabb skin_bounds(const SceneAnimation& animation, const DeformedMesh& d, const SceneGraph& graph) {
  Aabb out;
  if (d.skin < 0 || static_cast<std::size_t>(d.skin) >= animation.skins.size()) return out;
  const Skin& skin = animation.skins[static_cast<std::size_t>(d.skin)];
  const std::size_t joints = std::min(skin.joints.size(), d.joint_boxes.size());
  glm::dvec3 mn(std::numeric_limits<double>::infinity()), mx(-std::numeric_limits<double>::infinity());
  bool any = false;
  for (std::size_t j = 0; j < joints; ++j) {
    const Aabb& b = d.joint_boxes[j];
    if (b.empty()) continue;
    const glm::dmat4 m = skin_matrix(skin, j, graph);
    const glm::dvec3 c = 0.5 * (glm::dvec3(b.min) + glm::dvec3(b.max));
    const glm::dvec3 e = 0.5 * (glm::dvec3(b.max) - glm::dvec3(b.min));
    const glm::dvec3 wc(m * glm::dvec4(c, 1.0));
    glm::dvec3 we(0.0);
    for (int col = 0; col < 3; ++col) we += glm::abs(glm::dvec3(m[col])) * e[col];
    mn = glm::min(mn, wc - we);
    mx = glm::max(mx, wc + we);
    any = true;
  }
  if (!any) return out;
  constexpr float inf = std::numeric_limits<float>::infinity();
  for (int c = 0; c < 3; ++c) {
    out.min[c] = std::nextafter(static_cast<float>(mn[c]), -inf);
    out.max[c] = std::nextafter(static_cast<float>(mx[c]), inf);
  }
  return out;
}

void deform_positions(const SceneAnimation& animation, const DeformedMesh& d, const SceneGraph& graph,
                      std::size_t primitive, std::span<glm::vec3> out) noexcept {
  if (primitive >= d.primitives.size()) return;
  const DeformedPrimitive& p = d.primitives[primitive];
  const std::size_t n = std::min(out.size(), p.base.size());
  const Skin* skin = d.skin >= 0 && static_cast<std::size_t>(d.skin) < animation.skins.size()
                         ? &animation.skins[static_cast<std::size_t>(d.skin)]
                         : nullptr;
  const bool skinned = skin != nullptr && p.influences > 0;
  for (std::size_t v = 0; v < n; ++v) {
    glm::dvec3 m(p.base[v]);
    for (std::uint32_t k = 0; k < d.targets; ++k) {
      // Weights outside the file's range are clamped: the morph bounds hold unconditionally.
      const double w = std::clamp(d.weights[k], d.weight_min[k], d.weight_max[k]);
      m += w * glm::dvec3(p.deltas[static_cast<std::size_t>(k) * p.base.size() + v]);
    }
    if (skinned) {
      glm::dvec3 acc(0.0);
      double total = 0.0;
      for (std::uint32_t i = 0; i < p.influences; ++i) {
        const double w = p.weights[v * p.influences + i];
        if (w <= 0.0) continue;
        const std::uint32_t j = p.joints[v * p.influences + i];
        acc += w * glm::dvec3(skin_matrix(*skin, j, graph) * glm::dvec4(m, 1.0));
        total += w;
      }
      // Dividing by the (float-rounded) weight sum keeps p an exact convex combination.
      m = total > 0.0 ? acc / total : acc;
    }
    out[v] = glm::vec3(m);
  }
}

}  // namespace cullkit
