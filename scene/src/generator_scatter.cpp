// Scatter generator: instances of four shared meshes in a cube, uniform or in Gaussian clusters,
// grouped under one node per occupied cell of a coarse grid (about 64 objects per group) so that
// subtree bounds are spatially coherent.
#include <cullkit/scene/mesh_generators.hpp>
#include <cullkit/scene/scene_generators.hpp>

#include "generator_random.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cullkit {

namespace {

Mesh single(std::string name, Primitive p, glm::vec4 colour) {
  p.base_color = colour;
  Mesh m;
  m.name = std::move(name);
  m.primitives.push_back(std::move(p));
  return m;
}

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
  meshes[0] = scene.add_mesh(single("sphere", make_uv_sphere(0.5f, 16, 8), {0.8f, 0.3f, 0.3f, 1.0f}));
  meshes[1] = scene.add_mesh(single("torus", make_torus(0.4f, 0.12f, 24, 12), {0.3f, 0.7f, 0.3f, 1.0f}));
  meshes[2] = scene.add_mesh(single("box", make_box(glm::vec3(0.35f)), {0.3f, 0.4f, 0.8f, 1.0f}));
  Primitive ico = make_platonic(PlatonicSolid::icosahedron);
  for (glm::vec3& p : ico.positions) p *= 0.5f;
  meshes[3] = scene.add_mesh(single("icosahedron", ico, {0.8f, 0.7f, 0.2f, 1.0f}));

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

  // Group by grid cell (counting sort keeps generation order inside a group).
  const auto g =
      static_cast<std::uint32_t>(std::max(1.0, std::round(std::cbrt(static_cast<double>(n) / 64.0))));
  const float cell = 2.0f * extent / static_cast<float>(g);
  auto cell_of = [&](const glm::vec3& p) {
    auto axis = [&](float v) {
      const auto i = static_cast<std::int64_t>(std::floor((v + extent) / cell));
      return static_cast<std::uint32_t>(std::clamp<std::int64_t>(i, 0, g - 1));
    };
    return (axis(p.z) * g + axis(p.y)) * g + axis(p.x);
  };
  const std::size_t cells = static_cast<std::size_t>(g) * g * g;
  std::vector<std::uint32_t> start(cells + 1, 0);
  for (const Instance& in : instances) ++start[cell_of(in.position) + 1];
  for (std::size_t c = 0; c < cells; ++c) start[c + 1] += start[c];
  std::vector<std::uint32_t> order(n);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::uint32_t i = 0; i < n; ++i) order[fill[cell_of(instances[i].position)]++] = i;
  }
  std::size_t occupied = 0;
  for (std::size_t c = 0; c < cells; ++c) occupied += start[c + 1] > start[c] ? 1 : 0;

  scene.graph.reserve(n + occupied + 1);
  const NodeId root = scene.graph.add_node(invalid_node, "scatter", LocalTransform{});
  const glm::quat identity(1.0f, 0.0f, 0.0f, 0.0f);
  // All groups first, then their members group by group: parents precede children and each
  // group's children are contiguous.
  std::vector<NodeId> group_node(cells, invalid_node);
  for (std::size_t c = 0; c < cells; ++c) {
    if (start[c + 1] == start[c]) continue;
    const auto ix = static_cast<std::uint32_t>(c % g), iy = static_cast<std::uint32_t>(c / g % g),
               iz = static_cast<std::uint32_t>(c / g / g);
    const glm::vec3 centre = glm::vec3(-extent) + (glm::vec3(ix, iy, iz) + 0.5f) * cell;
    group_node[c] =
        scene.graph.add_node(root, {}, LocalTransform::from_trs(centre, identity, glm::vec3(1.0f)));
  }
  for (std::size_t c = 0; c < cells; ++c) {
    if (group_node[c] == invalid_node) continue;
    const glm::vec3 centre = scene.graph.local(group_node[c]).translation;
    for (std::uint32_t k = start[c]; k < start[c + 1]; ++k) {
      const Instance& in = instances[order[k]];
      scene.graph.add_node(group_node[c], {},
                           LocalTransform::from_trs(in.position - centre, in.rotation, glm::vec3(in.scale)),
                           meshes[in.mesh]);
    }
  }
  scene.graph.update_all();
  return scene;
}

}  // namespace cullkit
