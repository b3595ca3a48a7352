// cullkit cells and portals from glTF node extras (conventions in docs/portals.md):
//   "cullkit_cell": "name"                 the node's subtree lies in that cell;
//   "cullkit_cell_min"/"cullkit_cell_max"  optional explicit cell box, node space;
//   "cullkit_portal": ["cellA", "cellB"]   the node is a portal between two cells; its polygon
//   "cullkit_portal_polygon": [[x,y,z]...] (node space, convex, in order; "cullkit_portal_quad"
//                                          is the 4-vertex spelling), else the convex hull of the
//                                          node's (planar) mesh.
#include "gltf_internal.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace cullkit::gltf_detail {

namespace {

constexpr const char* kCell = "cullkit_cell";
constexpr const char* kCellMin = "cullkit_cell_min";
constexpr const char* kCellMax = "cullkit_cell_max";
constexpr const char* kPortal = "cullkit_portal";
constexpr const char* kPolygon = "cullkit_portal_polygon";
constexpr const char* kQuad = "cullkit_portal_quad";

glm::vec3 read_point(const tinygltf::Value& v, const std::string& path, const LoadContext& ctx) {
  if (!v.IsArray() || v.ArrayLen() != 3) ctx.fail(path, "expected [x, y, z]");
  glm::vec3 p;
  for (int k = 0; k < 3; ++k) {
    const tinygltf::Value& c = v.Get(k);
    if (!c.IsNumber()) ctx.fail(path, "expected [x, y, z] numbers");
    p[k] = static_cast<float>(c.GetNumberAsDouble());
    if (!std::isfinite(p[k])) ctx.fail(path, "coordinate is not finite");
  }
  return p;
}

glm::vec3 transform_point(const glm::mat4& m, const glm::vec3& p) {
  return glm::vec3(m * glm::vec4(p, 1.0f));
}

/// Convex hull, in order, of coplanar points (Andrew's monotone chain in the plane's basis).
/// Returns an empty polygon when the points are not planar or span no area.
std::vector<glm::vec3> planar_convex_hull(const std::vector<glm::vec3>& points) {
  if (points.size() < 3) return {};
  glm::vec3 lo = points[0];
  glm::vec3 hi = points[0];
  for (const auto& p : points) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  const float scale = std::max(glm::length(hi - lo), 1e-30f);
  // Normal from the largest triangle spanned by the first point, the farthest point and the
  // point farthest from their line.
  std::size_t a = 0;
  std::size_t b = 0;
  for (std::size_t i = 1; i < points.size(); ++i) {
    if (glm::length(points[i] - points[a]) > glm::length(points[b] - points[a])) b = i;
  }
  glm::vec3 normal(0.0f);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const glm::vec3 n = glm::cross(points[b] - points[a], points[i] - points[a]);
    if (glm::length(n) > glm::length(normal)) normal = n;
  }
  if (glm::length(normal) <= 1e-12f * scale * scale) return {};
  normal = glm::normalize(normal);
  for (const auto& p : points) {
    if (std::abs(glm::dot(p - points[a], normal)) > 1e-4f * scale) return {};
  }
  const glm::vec3 u = glm::normalize(points[b] - points[a]);
  const glm::vec3 v = glm::cross(normal, u);
  struct P2 {
    float x, y;
    std::size_t i;
  };
  std::vector<P2> q;
  q.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const glm::vec3 d = points[i] - points[a];
    q.push_back({glm::dot(d, u), glm::dot(d, v), i});
  }
  std::sort(q.begin(), q.end(),
            [](const P2& l, const P2& r) { return l.x < r.x || (l.x == r.x && l.y < r.y); });
  const auto cross = [](const P2& o, const P2& p, const P2& r) {
    return (p.x - o.x) * (r.y - o.y) - (p.y - o.y) * (r.x - o.x);
  };
  std::vector<P2> hull(2 * q.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], q[i]) <= 0.0f) --k;
    hull[k++] = q[i];
  }
  for (std::size_t i = q.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], q[i - 1]) <= 0.0f) --k;
    hull[k++] = q[i - 1];
  }
  hull.resize(k > 0 ? k - 1 : 0);
  std::vector<glm::vec3> out;
  for (const auto& h : hull) out.push_back(points[h.i]);
  if (out.size() < 3) return {};
  return out;
}

}  // namespace

bool is_portal_node(const tinygltf::Node& node) {
  return node.extras.IsObject() && node.extras.Has(kPortal);
}

void parse_cells_and_portals(const tinygltf::Model& model, std::span<const NodeId> node_ids, Scene& scene,
                             LoadContext& ctx) {
  std::unordered_map<std::string, std::uint32_t> cell_index;
  std::vector<std::int64_t> cell_of_node(scene.graph.size(), -1);
  for (std::size_t g = 0; g < model.nodes.size(); ++g) {
    const tinygltf::Value& extras = model.nodes[g].extras;
    if (node_ids[g] == invalid_node || !extras.IsObject() || !extras.Has(kCell)) continue;
    const std::string path = json_path("nodes", g) + ".extras.";
    const tinygltf::Value& name = extras.Get(kCell);
    if (!name.IsString() || name.Get<std::string>().empty())
      ctx.fail(path + kCell, "expected a non-empty cell name");
    const auto [it, inserted] =
        cell_index.try_emplace(name.Get<std::string>(), static_cast<std::uint32_t>(scene.cells.size()));
    if (inserted) scene.cells.push_back(Cell{name.Get<std::string>(), Aabb{}, {}});
    Cell& cell = scene.cells[it->second];
    const NodeId id = node_ids[g];
    cell_of_node[id] = it->second;
    const bool has_min = extras.Has(kCellMin);
    const bool has_max = extras.Has(kCellMax);
    if (has_min != has_max)
      ctx.fail(path + (has_min ? kCellMax : kCellMin), "cell box needs both min and max");
    if (has_min) {
      Aabb local{read_point(extras.Get(kCellMin), path + kCellMin, ctx),
                 read_point(extras.Get(kCellMax), path + kCellMax, ctx)};
      if (local.empty()) ctx.fail(path + kCellMin, "cell box min exceeds max");
      cell.bounds.expand(transform(local, scene.graph.world(id)));
    } else {
      cell.bounds.expand(scene.graph.subtree_bounds(id).aabb);
    }
  }
  if (!scene.cells.empty()) {
    // Parents precede children in the graph, so one forward sweep gives each node its innermost
    // cell; mesh nodes then join their cell.
    for (NodeId n = 0; n < scene.graph.size(); ++n) {
      const NodeId parent = scene.graph.parent(n);
      if (cell_of_node[n] < 0 && parent != invalid_node) cell_of_node[n] = cell_of_node[parent];
      if (cell_of_node[n] >= 0 && scene.graph.mesh(n) != no_mesh) {
        scene.cells[static_cast<std::size_t>(cell_of_node[n])].nodes.push_back(n);
      }
    }
    for (std::size_t c = 0; c < scene.cells.size(); ++c) {
      if (scene.cells[c].bounds.empty())
        ctx.warn("", "cell '" + scene.cells[c].name + "' has no geometry and no box");
    }
  }

  for (std::size_t g = 0; g < model.nodes.size(); ++g) {
    const tinygltf::Node& node = model.nodes[g];
    if (node_ids[g] == invalid_node || !is_portal_node(node)) continue;
    const std::string path = json_path("nodes", g) + ".extras.";
    const tinygltf::Value& cells = node.extras.Get(kPortal);
    if (!cells.IsArray() || cells.ArrayLen() != 2 || !cells.Get(0).IsString() || !cells.Get(1).IsString()) {
      ctx.fail(path + kPortal, "expected [\"cellA\", \"cellB\"]");
    }
    Portal portal;
    for (int k = 0; k < 2; ++k) {
      const auto it = cell_index.find(cells.Get(k).Get<std::string>());
      if (it == cell_index.end())
        ctx.fail(path + kPortal, "unknown cell '" + cells.Get(k).Get<std::string>() + "'");
      portal.cells[k] = it->second;
    }
    if (portal.cells[0] == portal.cells[1])
      ctx.fail(path + kPortal, "a portal must join two different cells");
    const glm::mat4& world = scene.graph.world(node_ids[g]);
    const char* explicit_key =
        node.extras.Has(kPolygon) ? kPolygon : (node.extras.Has(kQuad) ? kQuad : nullptr);
    std::vector<glm::vec3> local;
    if (explicit_key != nullptr) {
      const tinygltf::Value& poly = node.extras.Get(explicit_key);
      const bool quad = explicit_key == kQuad;
      if (!poly.IsArray() || poly.ArrayLen() < 3 || (quad && poly.ArrayLen() != 4) ||
          poly.ArrayLen() > 1024) {
        ctx.fail(path + explicit_key, quad ? "expected 4 points" : "expected 3 to 1024 points");
      }
      for (std::size_t i = 0; i < poly.ArrayLen(); ++i) {
        local.push_back(read_point(poly.Get(static_cast<int>(i)), path + explicit_key, ctx));
      }
    } else if (node.mesh >= 0) {
      for (const Primitive& p : scene.meshes[static_cast<std::size_t>(node.mesh)].primitives) {
        local.insert(local.end(), p.positions.begin(), p.positions.end());
      }
    } else {
      ctx.fail(path + kPortal, "a portal needs cullkit_portal_polygon, cullkit_portal_quad or a mesh");
    }
    std::vector<glm::vec3> world_points;
    world_points.reserve(local.size());
    for (const auto& p : local) world_points.push_back(transform_point(world, p));
    if (explicit_key != nullptr) {
      // Given in order: must be planar and convex, which its hull reproduces point for point.
      if (planar_convex_hull(world_points).size() != world_points.size()) {
        ctx.fail(path + explicit_key, "polygon is not planar, convex and non-degenerate");
      }
      portal.polygon = std::move(world_points);
    } else {
      portal.polygon = planar_convex_hull(world_points);
      if (portal.polygon.empty())
        ctx.fail(json_path("nodes", g) + ".mesh", "portal mesh is not planar with area");
    }
    scene.portals.push_back(std::move(portal));
  }
}

}  // namespace cullkit::gltf_detail
