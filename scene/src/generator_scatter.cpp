// Scatter generator: instances of four shared meshes in a cube, uniform or in Gaussian clusters,
// grouped under a two-level grid (cells of about 8 objects in blocks of 4 x 4 x 4 cells) so that
// subtree bounds are spatially coherent.
#include <cullkit/scene/mesh_generators.hpp>
#include <cullkit/scene/scene_generators.hpp>

#include "generator_mesh.hpp"
#include "generator_random.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cullkit {

namespace {

struct Instance {
  glm::vec3 position;
  glm::quat rotation;
  float scale;
  std::uint32_t mesh;
};

}  // namespace

Scene generate_scatter(const ScatterParams& params) {
  if (params.objects < 1 || params.objects > 1000000) {
    throw std::invalid_argument("scatter: n must be in [1, 1000000], got " + std::to_string(params.objects));
  }
  if (!(std::isfinite(params.extent) && params.extent >= 0.0f && params.extent <= 1e6f)) {
    throw std::invalid_argument("scatter: extent must be in [0, 1000000] metres (0 = automatic)");
  }
  const std::size_t n = params.objects;
  // Automatic extent: about one object per 4 m cube of space, never smaller than 10 m.
  const float extent =
      params.extent > 0.0f ? params.extent : std::max(10.0f, 2.0f * std::cbrt(static_cast<float>(n)) * 1.25f);
  detail::SplitMix64 rng(params.seed);

  Scene scene;
  std::int32_t meshes[4];
  meshes[0] = scene.add_mesh(
      detail::single_primitive_mesh("sphere", make_uv_sphere(0.5f, 16, 8), {0.8f, 0.3f, 0.3f, 1.0f}));
  meshes[1] = scene.add_mesh(
      detail::single_primitive_mesh("torus", make_torus(0.4f, 0.12f, 24, 12), {0.3f, 0.7f, 0.3f, 1.0f}));
  meshes[2] = scene.add_mesh(
      detail::single_primitive_mesh("box", make_box(glm::vec3(0.35f)), {0.3f, 0.4f, 0.8f, 1.0f}));
  Primitive ico = make_platonic(PlatonicSolid::icosahedron);
  for (glm::vec3& p : ico.positions) p *= 0.5f;
  meshes[3] = scene.add_mesh(detail::single_primitive_mesh("icosahedron", ico, {0.8f, 0.7f, 0.2f, 1.0f}));

  // Cluster centres (clustered mode): about 500 objects per cluster, sigma 2-8% of the cube.
  struct Cluster {
    glm::vec3 centre;
    float sigma;
  };
  std::vector<Cluster> clusters;
  if (params.clustered) {
    const std::size_t k = std::clamp<std::size_t>(n / 500, 1, 4096);
    for (std::size_t i = 0; i < k; ++i) {
      clusters.push_back(
          {glm::vec3(rng.uniform(-0.8f, 0.8f), rng.uniform(-0.8f, 0.8f), rng.uniform(-0.8f, 0.8f)) * extent,
           extent * rng.uniform(0.02f, 0.08f)});
    }
  }
  std::vector<Instance> instances(n);
  for (Instance& in : instances) {
    if (clusters.empty()) {
      in.position = {rng.uniform(-extent, extent), rng.uniform(-extent, extent),
                     rng.uniform(-extent, extent)};
    } else {
      const Cluster& c = clusters[rng.below(static_cast<std::uint32_t>(clusters.size()))];
      const glm::vec3 g(rng.normal(), rng.normal(), rng.normal());
      in.position = glm::clamp(c.centre + g * c.sigma, glm::vec3(-extent), glm::vec3(extent));
    }
    in.rotation = rng.rotation();
    in.scale = rng.uniform(0.5f, 2.0f);
    in.mesh = rng.below(4);
  }

  // Two-level grouping: fine grid cells of about 8 objects, inside coarse blocks of 4 x 4 x 4 fine
  // cells. A moved object then refits a small group, its block and the root instead of a group of
  // hundreds (the refit cost is the child count of every ancestor).
  constexpr std::uint32_t kBlock = 4;
  const auto g =
      static_cast<std::uint32_t>(std::max(1.0, std::round(std::cbrt(static_cast<double>(n) / 8.0))));
  const std::uint32_t gc = (g + kBlock - 1) / kBlock;
  const float cell = 2.0f * extent / static_cast<float>(g);
  auto fine_of = [&](const glm::vec3& p) {
    auto axis = [&](float v) {
      const auto i = static_cast<std::int64_t>(std::floor((v + extent) / cell));
      return static_cast<std::uint32_t>(std::clamp<std::int64_t>(i, 0, g - 1));
    };
    return glm::uvec3(axis(p.x), axis(p.y), axis(p.z));
  };
  // Sort key: block index * 64 + fine cell inside the block, so blocks and cells are contiguous.
  auto key_of = [&](const glm::uvec3& f) {
    const glm::uvec3 b = f / kBlock, s = f % kBlock;
    return ((b.z * gc + b.y) * gc + b.x) * kBlock * kBlock * kBlock + (s.z * kBlock + s.y) * kBlock + s.x;
  };
  const std::size_t keys = static_cast<std::size_t>(gc) * gc * gc * kBlock * kBlock * kBlock;
  std::vector<std::uint32_t> start(keys + 1, 0);
  std::vector<std::uint32_t> key(n);
  for (std::size_t i = 0; i < n; ++i) {
    key[i] = key_of(fine_of(instances[i].position));
    ++start[key[i] + 1];
  }
  for (std::size_t k = 0; k < keys; ++k) start[k + 1] += start[k];
  std::vector<std::uint32_t> order(n);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::uint32_t i = 0; i < n; ++i) order[fill[key[i]]++] = i;
  }
  auto fine_centre = [&](std::size_t k) {
    const auto b = static_cast<std::uint32_t>(k / (kBlock * kBlock * kBlock));
    const auto s = static_cast<std::uint32_t>(k % (kBlock * kBlock * kBlock));
    const glm::uvec3 f = glm::uvec3(b % gc, b / gc % gc, b / gc / gc) * kBlock +
                         glm::uvec3(s % kBlock, s / kBlock % kBlock, s / kBlock / kBlock);
    return glm::vec3(-extent) + (glm::vec3(f) + 0.5f) * cell;
  };
  constexpr std::size_t kPerBlock = kBlock * kBlock * kBlock;
  const std::size_t blocks = keys / kPerBlock;

  scene.graph.reserve(n + keys / 4 + blocks + 1);
  const NodeId root = scene.graph.add_node(invalid_node, "scatter", LocalTransform{});
  const glm::quat identity(1.0f, 0.0f, 0.0f, 0.0f);
  // Parents first: the blocks, then the fine groups, then the instances group by group.
  std::vector<NodeId> block_node(blocks, invalid_node), group_node(keys, invalid_node);
  std::vector<glm::vec3> block_centre(blocks);
  for (std::size_t b = 0; b < blocks; ++b) {
    if (start[(b + 1) * kPerBlock] == start[b * kPerBlock]) continue;
    const auto bi = static_cast<std::uint32_t>(b);
    const glm::uvec3 c(bi % gc, bi / gc % gc, bi / gc / gc);
    block_centre[b] = glm::vec3(-extent) + (glm::vec3(c * kBlock) + 0.5f * static_cast<float>(kBlock)) * cell;
    block_node[b] =
        scene.graph.add_node(root, {}, LocalTransform::from_trs(block_centre[b], identity, glm::vec3(1.0f)));
  }
  for (std::size_t k = 0; k < keys; ++k) {
    if (start[k + 1] == start[k]) continue;
    const std::size_t b = k / kPerBlock;
    group_node[k] = scene.graph.add_node(
        block_node[b], {},
        LocalTransform::from_trs(fine_centre(k) - block_centre[b], identity, glm::vec3(1.0f)));
  }
  for (std::size_t k = 0; k < keys; ++k) {
    if (group_node[k] == invalid_node) continue;
    const glm::vec3 centre = fine_centre(k);
    for (std::uint32_t i = start[k]; i < start[k + 1]; ++i) {
      const Instance& in = instances[order[i]];
      scene.graph.add_node(group_node[k], {},
                           LocalTransform::from_trs(in.position - centre, in.rotation, glm::vec3(in.scale)),
                           meshes[in.mesh]);
    }
  }
  scene.graph.update_all();
  return scene;
}

}  // namespace cullkit
