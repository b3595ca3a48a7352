// Rooms generator: a grid maze of square rooms. Doors form a random spanning tree of the room
// adjacency graph (every room reachable) plus about 15% extra doors that create loops. Each room
// owns its four walls, built inside its cell (half a wall thickness each), so every node belongs
// to exactly one cell and the cells tile the plan without overlap.
#include <cullkit/scene/mesh_generators.hpp>
#include <cullkit/scene/scene_generators.hpp>

#include "generator_mesh.hpp"
#include "generator_random.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <string>

namespace cullkit {

namespace {

void append(Primitive& dst, Primitive src, glm::vec3 offset) {
  const auto base = static_cast<std::uint32_t>(dst.positions.size());
  for (glm::vec3& p : src.positions) dst.positions.push_back(p + offset);
  for (std::uint32_t i : src.indices) dst.indices.push_back(i + base);
}

/// A table: top and four legs (five closed boxes), 1 x 1 footprint, height 1, base at y = 0.
Primitive make_table() {
  Primitive t;
  append(t, make_box({0.5f, 0.05f, 0.5f}), {0.0f, 0.95f, 0.0f});
  for (float x : {-0.42f, 0.42f})
    for (float z : {-0.42f, 0.42f}) append(t, make_box({0.05f, 0.45f, 0.05f}), {x, 0.45f, z});
  compute_vertex_normals(t);
  return t;
}

struct Edge {
  std::uint32_t a, b;  // rooms, a < b
  bool along_x;        // b is a's +x neighbour (else its +z neighbour)
};

struct UnionFind {
  std::vector<std::uint32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  std::uint32_t find(std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  bool unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return false;
    parent[a] = b;
    return true;
  }
};

/// A wall box in room space: [lo, hi].
struct WallBox {
  glm::vec3 lo, hi;
};

}  // namespace

Scene generate_rooms(const RoomsParams& params) {
  if (params.objects < 1 || params.objects > 1000000) {
    throw std::invalid_argument("rooms: n must be in [1, 1000000], got " + std::to_string(params.objects));
  }
  if (!(std::isfinite(params.room_size) && params.room_size >= 2.0f && params.room_size <= 1000.0f)) {
    throw std::invalid_argument("rooms: room_size must be in [2, 1000] metres");
  }
  if (!(std::isfinite(params.wall_height) && params.wall_height >= 1.0f && params.wall_height <= 100.0f)) {
    throw std::invalid_argument("rooms: wall_height must be in [1, 100] metres");
  }
  const std::size_t room_count =
      params.rooms != 0 ? params.rooms : std::max<std::size_t>(1, params.objects / 20);
  if (room_count > 100000) throw std::invalid_argument("rooms: rooms must be in [1, 100000]");
  if (room_count * 4 > params.objects) {
    throw std::invalid_argument("rooms: n=" + std::to_string(params.objects) + " is too small for " +
                                std::to_string(room_count) +
                                " rooms (each room needs at least 4 wall objects)");
  }
  detail::SplitMix64 rng(params.seed);
  const float size = params.room_size, height = params.wall_height;
  const float thick = std::min(0.1f, 0.02f * size);  // per-room half of a shared wall
  const float door_w = std::min(1.2f, 0.3f * size), door_h = std::min(2.1f, 0.8f * height);

  const auto cols = static_cast<std::uint32_t>(std::ceil(std::sqrt(static_cast<double>(room_count))));
  const auto R = static_cast<std::uint32_t>(room_count);
  auto origin = [&](std::uint32_t r) {
    return glm::vec3(static_cast<float>(r % cols) * size, 0.0f, static_cast<float>(r / cols) * size);
  };

  // Doors: random spanning tree (Kruskal over shuffled adjacencies) plus extra loop doors.
  std::vector<Edge> edges;
  for (std::uint32_t r = 0; r < R; ++r) {
    if (r % cols + 1 < cols && r + 1 < R) edges.push_back({r, r + 1, true});
    if (r + cols < R) edges.push_back({r, r + cols, false});
  }
  for (std::size_t i = edges.size(); i > 1; --i)
    std::swap(edges[i - 1], edges[rng.below(static_cast<std::uint32_t>(i))]);
  UnionFind uf(R);
  std::vector<Edge> doors;
  for (const Edge& e : edges) {
    if (uf.unite(e.a, e.b) || rng.uniform() < 0.15f) doors.push_back(e);
  }
  // Walls need room for their doors; the door centre lies at `offset` along the shared wall.
  const float lo_offset = thick + 0.5f * door_w + 0.1f, hi_offset = size - lo_offset;
  // Per room side (0 -x, 1 +x, 2 -z, 3 +z): door offset along the wall, if any.
  std::vector<std::array<std::optional<float>, 4>> side_door(R);
  std::vector<float> door_offset(doors.size());
  for (std::size_t d = 0; d < doors.size(); ++d) {
    const float off = rng.uniform(lo_offset, hi_offset);
    door_offset[d] = off;
    side_door[doors[d].a][doors[d].along_x ? 1 : 3] = off;
    side_door[doors[d].b][doors[d].along_x ? 0 : 2] = off;
  }

  // Wall boxes per room in room space.
  std::vector<std::vector<WallBox>> walls(R);
  std::size_t wall_total = 0;
  for (std::uint32_t r = 0; r < R; ++r) {
    for (int s = 0; s < 4; ++s) {
      const bool x_side = s < 2;  // wall spans z at fixed x
      const float a0 = (s % 2 == 0) ? 0.0f : size - thick, a1 = a0 + thick;
      auto make = [&](float t0, float t1, float y0, float y1) {
        walls[r].push_back(x_side ? WallBox{{a0, y0, t0}, {a1, y1, t1}}
                                  : WallBox{{t0, y0, a0}, {t1, y1, a1}});
      };
      if (const auto& off = side_door[r][static_cast<std::size_t>(s)]) {
        make(0.0f, *off - 0.5f * door_w, 0.0f, height);
        make(*off + 0.5f * door_w, size, 0.0f, height);
        if (door_h < height) make(*off - 0.5f * door_w, *off + 0.5f * door_w, door_h, height);
      } else {
        make(0.0f, size, 0.0f, height);
      }
    }
    wall_total += walls[r].size();
  }
  if (wall_total > params.objects) {
    throw std::invalid_argument("rooms: n=" + std::to_string(params.objects) + " is smaller than the " +
                                std::to_string(wall_total) + " wall objects of " + std::to_string(R) +
                                " rooms; raise n or lower rooms");
  }
  const std::size_t furniture = params.objects - wall_total;

  Scene scene;
  Primitive unit = make_box(glm::vec3(0.5f));
  for (glm::vec3& p : unit.positions) p += glm::vec3(0.5f);  // unit cube [0,1]^3: scale = size
  const std::int32_t wall_mesh =
      scene.add_mesh(detail::single_primitive_mesh("wall", unit, {0.85f, 0.83f, 0.78f, 1.0f}));
  Primitive crate = make_box(glm::vec3(0.5f));
  for (glm::vec3& p : crate.positions) p.y += 0.5f;
  const std::int32_t cabinet_mesh =
      scene.add_mesh(detail::single_primitive_mesh("cabinet", crate, {0.55f, 0.4f, 0.3f, 1.0f}));
  const std::int32_t table_mesh =
      scene.add_mesh(detail::single_primitive_mesh("table", make_table(), {0.6f, 0.45f, 0.3f, 1.0f}));
  Primitive ball = make_uv_sphere(0.5f, 12, 6);
  for (glm::vec3& p : ball.positions) p.y += 0.5f;
  const std::int32_t lamp_mesh =
      scene.add_mesh(detail::single_primitive_mesh("lamp", ball, {0.95f, 0.9f, 0.6f, 1.0f}));

  scene.graph.reserve(params.objects + R + 1);
  scene.cells.resize(R);
  const NodeId root = scene.graph.add_node(invalid_node, "rooms", LocalTransform{});
  const glm::quat identity(1.0f, 0.0f, 0.0f, 0.0f);
  const float inner_lo = thick + 0.2f, inner_hi = size - thick - 0.2f;
  // Rooms are grouped in blocks of 4 x 4 (graph only; cells stay indexed by room).
  constexpr std::uint32_t kBlock = 4;
  const std::uint32_t rows = (R + cols - 1) / cols;
  for (std::uint32_t bz = 0; bz * kBlock < rows; ++bz) {
    for (std::uint32_t bx = 0; bx * kBlock < cols; ++bx) {
      const glm::vec3 block_origin(static_cast<float>(bx * kBlock) * size, 0.0f,
                                   static_cast<float>(bz * kBlock) * size);
      NodeId block = invalid_node;
      for (std::uint32_t rz = bz * kBlock; rz < std::min(rows, (bz + 1) * kBlock); ++rz) {
        for (std::uint32_t rx = bx * kBlock; rx < std::min(cols, (bx + 1) * kBlock); ++rx) {
          const std::uint32_t r = rz * cols + rx;
          if (r >= R) continue;
          if (block == invalid_node) {
            block = scene.graph.add_node(root, {},
                                         LocalTransform::from_trs(block_origin, identity, glm::vec3(1.0f)));
          }
          Cell& cell = scene.cells[r];
          cell.name = "room_" + std::to_string(r);
          cell.bounds.min = origin(r);
          cell.bounds.max = origin(r) + glm::vec3(size, height, size);
          const NodeId room = scene.graph.add_node(
              block, cell.name,
              LocalTransform::from_trs(origin(r) - block_origin, identity, glm::vec3(1.0f)));
          const std::size_t own_furniture = furniture / R + (r < furniture % R ? 1 : 0);
          cell.nodes.reserve(walls[r].size() + own_furniture);
          for (const WallBox& w : walls[r]) {
            cell.nodes.push_back(scene.graph.add_node(
                room, {}, LocalTransform::from_trs(w.lo, identity, w.hi - w.lo), wall_mesh));
          }
          for (std::size_t f = 0; f < own_furniture; ++f) {
            const std::uint32_t kind = rng.below(10);
            std::int32_t mesh = cabinet_mesh;
            glm::vec3 scale;
            if (kind < 4) {
              scale = {rng.uniform(0.4f, 1.2f), rng.uniform(0.5f, std::min(2.2f, 0.9f * height)),
                       rng.uniform(0.4f, 0.8f)};
            } else if (kind < 8) {
              mesh = table_mesh;
              scale = {rng.uniform(0.8f, 1.8f), rng.uniform(0.7f, 0.8f), rng.uniform(0.6f, 1.0f)};
            } else {
              mesh = lamp_mesh;
              scale = glm::vec3(rng.uniform(0.2f, 0.5f));
            }
            // Keep the footprint inside the room whatever the quarter turn (radius of the footprint).
            const float reach = 0.5f * std::max(scale.x, scale.z) * 1.4143f;
            const float lo = std::min(inner_lo + reach, 0.5f * size),
                        hi = std::max(inner_hi - reach, 0.5f * size);
            const glm::vec3 pos(rng.uniform(lo, hi), 0.0f, rng.uniform(lo, hi));
            cell.nodes.push_back(scene.graph.add_node(
                room, {}, LocalTransform::from_trs(pos, detail::quarter_turn_y(rng.below(4)), scale), mesh));
          }
        }
      }
    }
  }
  // Portals: the door opening on the shared boundary plane of the two cells.
  scene.portals.reserve(doors.size());
  for (std::size_t d = 0; d < doors.size(); ++d) {
    const Edge& e = doors[d];
    const glm::vec3 o = origin(e.a);
    const float t0 = door_offset[d] - 0.5f * door_w, t1 = door_offset[d] + 0.5f * door_w;
    Portal p;
    if (e.along_x) {
      const float x = o.x + size;
      p.polygon = {{x, 0.0f, o.z + t0}, {x, 0.0f, o.z + t1}, {x, door_h, o.z + t1}, {x, door_h, o.z + t0}};
    } else {
      const float z = o.z + size;
      p.polygon = {{o.x + t0, 0.0f, z}, {o.x + t0, door_h, z}, {o.x + t1, door_h, z}, {o.x + t1, 0.0f, z}};
    }
    p.cells[0] = e.a;
    p.cells[1] = e.b;
    scene.portals.push_back(std::move(p));
  }
  scene.graph.update_all();
  return scene;
}

}  // namespace cullkit
