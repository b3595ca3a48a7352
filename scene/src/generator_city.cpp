// City generator: a square street grid of box buildings, grouped into districts of 4 x 4 lots and
// quarters of 4 x 4 districts.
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

constexpr std::size_t kDistrictLots = 4;      // lots per district side (subtree granularity)
constexpr std::size_t kQuarterDistricts = 4;  // districts per quarter side

/// A unit-footprint building with a setback: a full box up to 70% of the height, then a narrower
/// one (two closed boxes in one primitive), base at y = 0, top at y = 1.
Primitive make_setback_tower() {
  Primitive base = make_box({0.5f, 0.35f, 0.5f});
  Primitive top = make_box({0.3f, 0.15f, 0.3f});
  for (glm::vec3& p : base.positions) p.y += 0.35f;
  for (glm::vec3& p : top.positions) p.y += 0.85f;
  const auto offset = static_cast<std::uint32_t>(base.positions.size());
  base.positions.insert(base.positions.end(), top.positions.begin(), top.positions.end());
  for (std::uint32_t i : top.indices) base.indices.push_back(i + offset);
  compute_vertex_normals(base);
  return base;
}

}  // namespace

Scene generate_city(const CityParams& params) {
  if (params.objects < 1 || params.objects > 1000000) {
    throw std::invalid_argument("city: n must be in [1, 1000000], got " + std::to_string(params.objects));
  }
  if (!(std::isfinite(params.block) && std::isfinite(params.street) && params.street > 0.0f &&
        params.block > params.street && params.block <= 10000.0f)) {
    throw std::invalid_argument("city: need 0 < street < block <= 10000 (metres)");
  }
  if (!(std::isfinite(params.max_height) && params.max_height > 0.0f && params.max_height <= 10000.0f)) {
    throw std::invalid_argument("city: max_height must be in (0, 10000] metres");
  }
  Scene scene;
  detail::SplitMix64 rng(params.seed);
  // Unit box with its base at y = 0 so that scale.y is the building height.
  Primitive unit = make_box(glm::vec3(0.5f));
  for (glm::vec3& p : unit.positions) p.y += 0.5f;
  const std::int32_t box =
      scene.add_mesh(detail::single_primitive_mesh("building", unit, {0.75f, 0.72f, 0.68f, 1.0f}));
  const std::int32_t tower = scene.add_mesh(
      detail::single_primitive_mesh("tower", make_setback_tower(), {0.6f, 0.66f, 0.75f, 1.0f}));
  const std::int32_t ground_mesh = scene.add_mesh(
      detail::single_primitive_mesh("ground", make_box(glm::vec3(0.5f)), {0.3f, 0.3f, 0.32f, 1.0f}));

  const std::size_t n = params.objects;
  const auto side = static_cast<std::size_t>(std::ceil(std::sqrt(static_cast<double>(n))));
  const std::size_t rows = (n + side - 1) / side;  // lot rows actually used
  const float pitch = params.block;
  const float half_w = 0.5f * pitch * static_cast<float>(side),
              half_d = 0.5f * pitch * static_cast<float>(rows);
  const float max_dist = std::sqrt(half_w * half_w + half_d * half_d);
  const std::size_t districts_x = (side + kDistrictLots - 1) / kDistrictLots;
  const std::size_t districts_z = (rows + kDistrictLots - 1) / kDistrictLots;
  scene.graph.reserve(n + 2 * districts_x * districts_z + 2);

  const NodeId root = scene.graph.add_node(invalid_node, "city", LocalTransform{});
  // Ground slab: top face at y = 0, one street width beyond the outer lots.
  const float margin = params.street;
  scene.graph.add_node(
      root, "ground",
      LocalTransform::from_trs({0.0f, -0.5f, 0.0f}, glm::quat(1.0f, 0.0f, 0.0f, 0.0f),
                               {2.0f * half_w + 2.0f * margin, 1.0f, 2.0f * half_d + 2.0f * margin}),
      ground_mesh);
  const float footprint = params.block - params.street;
  const glm::quat identity(1.0f, 0.0f, 0.0f, 0.0f);
  // Districts of 4 x 4 lots inside quarters of 4 x 4 districts; nodes are created when their first
  // building is, so parents always precede children.
  const std::size_t quarter_lots = kDistrictLots * kQuarterDistricts;
  for (std::size_t qz = 0; qz * quarter_lots < rows; ++qz) {
    for (std::size_t qx = 0; qx * quarter_lots < side; ++qx) {
      const glm::vec3 quarter_corner(static_cast<float>(qx * quarter_lots) * pitch - half_w, 0.0f,
                                     static_cast<float>(qz * quarter_lots) * pitch - half_d);
      NodeId quarter = invalid_node;
      for (std::size_t dz = qz * kQuarterDistricts; dz < (qz + 1) * kQuarterDistricts; ++dz) {
        for (std::size_t dx = qx * kQuarterDistricts; dx < (qx + 1) * kQuarterDistricts; ++dx) {
          const glm::vec3 corner(static_cast<float>(dx * kDistrictLots) * pitch - half_w, 0.0f,
                                 static_cast<float>(dz * kDistrictLots) * pitch - half_d);
          NodeId district = invalid_node;
          for (std::size_t lz = dz * kDistrictLots; lz < std::min(rows, (dz + 1) * kDistrictLots); ++lz) {
            for (std::size_t lx = dx * kDistrictLots; lx < std::min(side, (dx + 1) * kDistrictLots); ++lx) {
              if (lz * side + lx >= n) continue;
              if (quarter == invalid_node) {
                quarter = scene.graph.add_node(
                    root, {}, LocalTransform::from_trs(quarter_corner, identity, glm::vec3(1.0f)));
              }
              if (district == invalid_node) {
                district = scene.graph.add_node(
                    quarter, {},
                    LocalTransform::from_trs(corner - quarter_corner, identity, glm::vec3(1.0f)));
              }
              const glm::vec3 centre((static_cast<float>(lx) + 0.5f) * pitch - half_w, 0.0f,
                                     (static_cast<float>(lz) + 0.5f) * pitch - half_d);
              // Taller towards the centre, with a heavy tail of tall buildings (u^3).
              const float centrality = 1.0f - 0.7f * glm::length(glm::vec2(centre.x, centre.z)) / max_dist;
              const float u = rng.uniform();
              const float height =
                  params.max_height * std::max(0.05f, centrality * (0.1f + 0.9f * u * u * u));
              const glm::vec3 scale(footprint * rng.uniform(0.6f, 1.0f), height,
                                    footprint * rng.uniform(0.6f, 1.0f));
              const bool is_tower = height > 0.45f * params.max_height && rng.uniform() < 0.5f;
              scene.graph.add_node(district, {}, LocalTransform::from_trs(centre - corner, identity, scale),
                                   is_tower ? tower : box);
            }
          }
        }
      }
    }
  }
  scene.graph.update_all();
  return scene;
}

}  // namespace cullkit
