// Seeded moving-node paths for generated scenes (scene_motion.hpp).
#include <cullkit/scene/scene_motion.hpp>

#include "generator_random.hpp"

#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cmath>

namespace cullkit {

LocalTransform SceneMotion::local_at(std::size_t i, double t) const noexcept {
  const glm::vec4& p = path[i];
  LocalTransform l = base[i];
  // A circle through the starting point (offset 0 at t = 0), in double so that long runs keep
  // their precision, then the spin about +y applied before the node's own rotation.
  const double a = static_cast<double>(p.y) * t + static_cast<double>(p.z);
  const double r = p.x;
  l.translation += glm::vec3(static_cast<float>(r * (std::cos(a) - std::cos(static_cast<double>(p.z)))), 0.0f,
                             static_cast<float>(r * (std::sin(a) - std::sin(static_cast<double>(p.z)))));
  const auto spin = static_cast<float>(std::fmod(static_cast<double>(p.w) * t, 6.283185307179586));
  l.rotation = glm::angleAxis(spin, glm::vec3(0.0f, 1.0f, 0.0f)) * l.rotation;
  return l;
}

void SceneMotion::apply(SceneGraph& graph, double t) const {
  for (std::size_t i = 0; i < nodes.size(); ++i) graph.set_local(nodes[i], local_at(i, t));
}

SceneMotion generate_motion(const Scene& scene, const MotionParams& params) {
  SceneMotion m;
  const SceneGraph& g = scene.graph;
  std::vector<NodeId> candidates;
  for (NodeId n = 0; n < g.size(); ++n) {
    if (g.mesh(n) != no_mesh && g.first_child(n) == invalid_node && !g.local(n).use_matrix) {
      candidates.push_back(n);
    }
  }
  const double f = std::clamp(params.fraction, 0.0, 1.0);
  const auto count = static_cast<std::size_t>(std::llround(f * static_cast<double>(candidates.size())));
  detail::SplitMix64 rng(params.seed ^ 0x6d6f76696e67ull);  // "moving": independent of the scene's stream
  // Partial Fisher-Yates: the first `count` entries are a uniform sample.
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t j = i + rng.below(static_cast<std::uint32_t>(candidates.size() - i));
    std::swap(candidates[i], candidates[j]);
  }
  candidates.resize(count);
  std::sort(candidates.begin(), candidates.end());
  for (const NodeId n : candidates) {
    const LocalTransform& l = g.local(n);
    // Footprint of the node's mesh in its parent's frame (scale x/z of its local bounds).
    const Aabb& b = g.mesh_bounds(g.mesh(n)).aabb;
    const glm::vec3 e = b.empty() ? glm::vec3(1.0f) : (b.max - b.min) * glm::abs(l.scale);
    const float footprint = std::max({e.x, e.z, 0.5f});
    const float radius = footprint * rng.uniform(1.0f, 4.0f);
    const float speed = rng.uniform(4.0f, 12.0f);  // m/s along the circle
    const float phase = rng.uniform(0.0f, 6.2831853f);
    const float spin = rng.uniform(0.2f, 1.0f) * (rng.uniform() < 0.5f ? -1.0f : 1.0f);
    m.nodes.push_back(n);
    m.base.push_back(l);
    m.path.emplace_back(radius, speed / radius, phase, spin);
  }
  return m;
}

}  // namespace cullkit
