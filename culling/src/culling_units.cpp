// Culling units: objects (mesh instances) and clusters (meshoptimizer meshlets of large
// primitives) with world-space bounds and normal cones, plus the graph preorder, portal graph and
// cell assignment used by the stages.
#include "culler_impl.hpp"

#include <cullkit/raster/occlusion_buffer.hpp>
#include <cullkit/scene/inner_box.hpp>
#include <cullkit/scene/inner_polytope.hpp>
#include <cullkit/scene/mesh_generators.hpp>
#include <cullkit/spatial/bvh.hpp>

#include <meshoptimizer.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>

namespace cullkit::detail {
namespace {

struct TriKey {
  std::uint32_t a, b, c;  // rotation with the smallest index first (winding kept)
  std::uint32_t tri;
  bool operator<(const TriKey& o) const noexcept {
    if (a != o.a) return a < o.a;
    if (b != o.b) return b < o.b;
    if (c != o.c) return c < o.c;
    return tri < o.tri;
  }
};

TriKey make_key(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t tri) noexcept {
  if (b < a && b <= c) return {b, c, a, tri};
  if (c < a && c < b) return {c, a, b, tri};
  return {a, b, c, tri};
}

void push_soa(std::vector<float>& cx, std::vector<float>& cy, std::vector<float>& cz, std::vector<float>& ex,
              std::vector<float>& ey, std::vector<float>& ez, const Aabb& box) {
  if (box.empty()) {
    cx.push_back(0.0f), cy.push_back(0.0f), cz.push_back(0.0f);
    ex.push_back(-1.0f), ey.push_back(-1.0f), ez.push_back(-1.0f);
    return;
  }
  const glm::vec3 c = box.center(), e = box.half_extents();
  cx.push_back(c.x), cy.push_back(c.y), cz.push_back(c.z);
  ex.push_back(e.x), ey.push_back(e.y), ez.push_back(e.z);
}

// Splits one primitive into meshlets; appends local clusters and the triangle -> cluster map.
void cluster_primitive(const Primitive& prim, std::uint32_t prim_index, const ClusterConfig& cfg,
                       CullUnits& u, std::uint32_t mesh_first_local) {
  const std::size_t tri_count = prim.triangle_count();
  const std::size_t max_meshlets =
      meshopt_buildMeshletsBound(prim.indices.size(), cfg.max_vertices, cfg.max_triangles);
  std::vector<meshopt_Meshlet> meshlets(max_meshlets);
  std::vector<unsigned int> mverts(max_meshlets * cfg.max_vertices);
  std::vector<unsigned char> mtris(max_meshlets * cfg.max_triangles * 3);
  const std::size_t count =
      meshopt_buildMeshlets(meshlets.data(), mverts.data(), mtris.data(), prim.indices.data(),
                            prim.indices.size(), &prim.positions[0].x, prim.positions.size(),
                            sizeof(glm::vec3), cfg.max_vertices, cfg.max_triangles, cfg.cone_weight);
  std::vector<TriKey> keys(tri_count);
  for (std::size_t t = 0; t < tri_count; ++t) {
    keys[t] = make_key(prim.indices[3 * t], prim.indices[3 * t + 1], prim.indices[3 * t + 2],
                       static_cast<std::uint32_t>(t));
  }
  std::sort(keys.begin(), keys.end());
  std::vector<std::uint8_t> used(tri_count, 0);
  const std::size_t map_offset = u.tri_cluster.size();
  u.tri_cluster.resize(map_offset + tri_count, no_index);
  auto find_tri = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) -> std::uint32_t {
    const TriKey k = make_key(a, b, c, 0);
    auto it = std::lower_bound(keys.begin(), keys.end(), k);
    for (; it != keys.end() && it->a == k.a && it->b == k.b && it->c == k.c; ++it) {
      if (!used[it->tri]) {
        used[it->tri] = 1;
        return it->tri;
      }
    }
    return no_index;
  };
  auto begin_cluster = [&]() {
    u.local_primitive.push_back(prim_index);
    u.local_index_begin.push_back(static_cast<std::uint32_t>(u.local_indices.size()));
  };
  for (std::size_t m = 0; m < count; ++m) {
    const meshopt_Meshlet& ml = meshlets[m];
    const std::uint32_t local = static_cast<std::uint32_t>(u.local_primitive.size()) - mesh_first_local;
    begin_cluster();
    for (unsigned t = 0; t < ml.triangle_count; ++t) {
      const unsigned char* tri = &mtris[ml.triangle_offset + 3 * t];
      const std::uint32_t a = mverts[ml.vertex_offset + tri[0]], b = mverts[ml.vertex_offset + tri[1]],
                          c = mverts[ml.vertex_offset + tri[2]];
      u.local_indices.insert(u.local_indices.end(), {a, b, c});
      const std::uint32_t orig = find_tri(a, b, c);
      if (orig != no_index) u.tri_cluster[map_offset + orig] = local;
    }
  }
  // Triangles meshoptimizer did not emit (none expected) go to extra clusters, so every triangle
  // has a cluster and no geometry is lost for culling or the oracle.
  std::uint32_t in_extra = cfg.max_triangles;
  for (std::size_t t = 0; t < tri_count; ++t) {
    if (used[t]) continue;
    if (in_extra >= cfg.max_triangles) {
      begin_cluster();
      in_extra = 0;
    }
    const std::uint32_t local = static_cast<std::uint32_t>(u.local_primitive.size()) - 1u - mesh_first_local;
    u.local_indices.insert(u.local_indices.end(),
                           {prim.indices[3 * t], prim.indices[3 * t + 1], prim.indices[3 * t + 2]});
    u.tri_cluster[map_offset + t] = local;
    ++in_extra;
  }
}

// Opposite-vertex tables for the occlusion buffer's watertight coverage, once per mesh (shared
// by its instances): per unclustered primitive, and for clustered ones over the run of their
// clusters' triangles in local_indices (the same triangles in meshlet order, so every edge
// finds its neighbour even in another cluster).
void build_occluder_adjacency(const Scene& scene, CullUnits& u) {
  u.prim_opposite_begin.clear();
  u.prim_opposite.clear();
  u.prim_convex.clear();
  u.prim_convex_parts.clear();
  u.convex_vertex_begin.assign(1, 0);
  u.convex_plane_begin.assign(1, 0);
  u.convex_vertices.clear();
  u.convex_planes.clear();
  u.convex_adjacent.clear();
  std::vector<glm::vec3> convex_vertices;
  std::vector<std::uint32_t> convex_planes, convex_adjacent, part_vertex_begin, part_plane_begin;
  // Appends one convex occluder: `vertices[v0, v1)` with plane triples `planes[q0, q1)` and their
  // adjacency masks.
  const auto add_convex = [&](std::uint32_t v0, std::uint32_t v1, std::uint32_t q0, std::uint32_t q1) {
    u.convex_vertices.insert(u.convex_vertices.end(), convex_vertices.begin() + v0,
                             convex_vertices.begin() + v1);
    u.convex_planes.insert(u.convex_planes.end(), convex_planes.begin() + q0, convex_planes.begin() + q1);
    u.convex_adjacent.insert(u.convex_adjacent.end(), convex_adjacent.begin() + q0 / 3,
                             convex_adjacent.begin() + q1 / 3);
    u.convex_vertex_begin.push_back(static_cast<std::uint32_t>(u.convex_vertices.size()));
    u.convex_plane_begin.push_back(static_cast<std::uint32_t>(u.convex_planes.size()));
  };
  u.local_opposite.assign(u.local_indices.size(), no_opposite_vertex);
  u.mesh_inner_convex.assign(scene.meshes.size(), no_index);
  for (std::size_t m = 0; m < scene.meshes.size(); ++m) {
    const Mesh& mesh = scene.meshes[m];
    for (std::size_t p = 0; p < mesh.primitives.size(); ++p) {
      const Primitive& prim = mesh.primitives[p];
      if (u.prim_tri_begin[u.mesh_prim_begin[m] + p] != no_index || prim.indices.size() % 3 != 0) {
        u.prim_opposite_begin.push_back(no_index);
        u.prim_convex.push_back(no_index);
        u.prim_convex_parts.push_back(0);
        continue;
      }
      // Closed convex primitives (boxes, most buildings) are drawn as one solid: one setup per
      // instance instead of one per triangle, and no cracks at shared edges or vertices; a
      // primitive of separate convex solids (a tower with a setback) as one solid per part.
      const auto first = static_cast<std::uint32_t>(u.convex_vertex_begin.size() - 1);
      if (build_convex_occluder(prim.positions, prim.indices, convex_vertices, convex_planes,
                                convex_adjacent)) {
        u.prim_convex.push_back(first);
        u.prim_convex_parts.push_back(1);
        add_convex(0, static_cast<std::uint32_t>(convex_vertices.size()), 0,
                   static_cast<std::uint32_t>(convex_planes.size()));
      } else if (build_convex_parts(prim.positions, prim.indices, convex_vertices, convex_planes,
                                    part_vertex_begin, part_plane_begin, convex_adjacent)) {
        const std::size_t parts = part_vertex_begin.size() - 1;
        u.prim_convex.push_back(first);
        u.prim_convex_parts.push_back(static_cast<std::uint32_t>(parts));
        for (std::size_t i = 0; i < parts; ++i) {
          add_convex(part_vertex_begin[i], part_vertex_begin[i + 1], part_plane_begin[i],
                     part_plane_begin[i + 1]);
        }
      } else {
        u.prim_convex.push_back(no_index);
        u.prim_convex_parts.push_back(0);
      }
      const std::size_t at = u.prim_opposite.size();
      u.prim_opposite_begin.push_back(static_cast<std::uint32_t>(at));
      u.prim_opposite.resize(at + prim.indices.size());
      (void)build_welded_opposite_vertices(
          prim.positions, prim.indices,
          std::span<std::uint32_t>(u.prim_opposite.data() + at, prim.indices.size()));
    }
    const std::uint32_t lc0 = u.mesh_cluster_first[m], lc1 = u.mesh_cluster_first[m + 1];
    // A clustered mesh's largest solid primitive gets a convex polytope inside it (a box, its
    // corners cut where that is larger), drawn as one convex occluder: one setup where its
    // thousands of sub-pixel triangles need a union draw. The inner box is the fallback should
    // the exact convexity check refuse the polytope's float vertices.
    const Primitive* solid = nullptr;
    for (const Primitive& prim : mesh.primitives) {
      if (prim.solid && (solid == nullptr || prim.triangle_count() > solid->triangle_count())) solid = &prim;
    }
    if (lc0 < lc1 && solid != nullptr) {
      bool built = false;
      if (const std::optional<InnerPolytope> inner = inner_polytope(solid->positions, solid->indices))
        built = build_convex_occluder(inner->positions, inner->indices, convex_vertices, convex_planes,
                                      convex_adjacent);
      if (!built) {
        if (const std::optional<Aabb> box = inner_box(solid->positions, solid->indices)) {
          // The unit box's corners mapped to the box's own float corners (no rounding).
          Primitive proxy = make_box(glm::vec3(1.0f));
          for (glm::vec3& p : proxy.positions)
            p = glm::mix(box->min, box->max, glm::greaterThan(p, glm::vec3(0.0f)));
          built = build_convex_occluder(proxy.positions, proxy.indices, convex_vertices, convex_planes,
                                        convex_adjacent);
        }
      }
      if (built) {
        u.mesh_inner_convex[m] = static_cast<std::uint32_t>(u.convex_vertex_begin.size() - 1);
        add_convex(0, static_cast<std::uint32_t>(convex_vertices.size()), 0,
                   static_cast<std::uint32_t>(convex_planes.size()));
      }
    }
    for (std::uint32_t lc = lc0; lc < lc1;) {
      std::uint32_t end = lc + 1;
      while (end < lc1 && u.local_primitive[end] == u.local_primitive[lc]) ++end;
      const std::uint32_t i0 = u.local_index_begin[lc], i1 = u.local_index_begin[end];
      const Primitive& prim = mesh.primitives[u.local_primitive[lc]];
      (void)build_welded_opposite_vertices(
          prim.positions, std::span<const std::uint32_t>(u.local_indices.data() + i0, i1 - i0),
          std::span<std::uint32_t>(u.local_opposite.data() + i0, i1 - i0));
      lc = end;
    }
  }
}

// The distinct vertices and the local-space normal cone of every mesh-local cluster, once per
// mesh: instances transform these instead of recomputing meshlet bounds from their triangles.
void build_local_cluster_data(const Scene& scene, CullUnits& u) {
  u.local_vertex_begin.assign(1, 0);
  u.local_vertices.clear();
  u.local_cone.clear();
  u.local_cluster_aabb.clear();
  u.local_cluster_sphere.clear();
  u.local_cluster_obb.clear();
  std::vector<std::uint32_t> distinct;
  std::vector<glm::vec3> points;
  for (std::size_t m = 0; m < scene.meshes.size(); ++m) {
    const Mesh& mesh = scene.meshes[m];
    for (std::uint32_t lc = u.mesh_cluster_first[m]; lc < u.mesh_cluster_first[m + 1]; ++lc) {
      const Primitive& prim = mesh.primitives[u.local_primitive[lc]];
      const std::uint32_t i0 = u.local_index_begin[lc], i1 = u.local_index_begin[lc + 1];
      distinct.assign(u.local_indices.begin() + i0, u.local_indices.begin() + i1);
      std::sort(distinct.begin(), distinct.end());
      distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
      u.local_vertices.insert(u.local_vertices.end(), distinct.begin(), distinct.end());
      u.local_vertex_begin.push_back(static_cast<std::uint32_t>(u.local_vertices.size()));
      const meshopt_Bounds mb =
          meshopt_computeClusterBounds(u.local_indices.data() + i0, i1 - i0, &prim.positions[0].x,
                                       prim.positions.size(), sizeof(glm::vec3));
      u.local_cone.push_back({glm::vec3(mb.cone_apex[0], mb.cone_apex[1], mb.cone_apex[2]),
                              glm::vec3(mb.cone_axis[0], mb.cone_axis[1], mb.cone_axis[2]), mb.cone_cutoff});
      // Local bounds of the cluster's vertices: an instance transforms these (conservative under
      // any affine matrix), at build and whenever it moves, so both give the same boxes.
      Aabb box;
      for (const std::uint32_t vi : distinct) box.expand(prim.positions[vi]);
      float r2 = 0.0f;
      const glm::vec3 c = box.center();
      for (const std::uint32_t vi : distinct) {
        const glm::vec3 d = prim.positions[vi] - c;
        r2 = std::max(r2, glm::dot(d, d));
      }
      u.local_cluster_aabb.push_back(box);
      // An oriented box for the footprint occludee test: a cluster is a patch of surface, so its
      // normal cone's axis (the mean normal) is the natural thin axis.
      points.clear();
      for (const std::uint32_t vi : distinct) points.push_back(prim.positions[vi]);
      u.local_cluster_obb.push_back(obb_around_axis(points, u.local_cone.back().axis));
      u.local_cluster_sphere.push_back(Sphere{c, std::sqrt(r2) * (1.0f + 1e-6f) + 1e-6f * glm::length(c)});
    }
  }
}

// Relative tolerance of is_similarity() and the cutoff slack that covers it and the rounding of
// a transformed cone (the backface test adds its own margin on top).
constexpr float similarity_tolerance = 1e-5f;
constexpr float transformed_cone_slack = 4e-5f;

// True when the linear part is a rotation (mirrored or not) times a uniform scale: A^T A = s^2 I
// to similarity_tolerance. Such a map preserves angles, so a valid normal cone maps to a valid
// normal cone (apex by the matrix, axis by A: with a mirroring A the renderer flips the winding,
// and the flipped world normal of a triangle is A n / s).

// The world cone of a local cone under a similarity (cutoff widened by the slack; a cone that
// cannot cull stays so).
void transform_cone(const CullUnits::LocalCone& cone, const glm::mat4& w, ClusterInfo& ci) noexcept {
  const glm::vec3 axis = glm::mat3(w) * cone.axis;
  const float len = glm::length(axis);
  ci.cone_apex = glm::vec3(w * glm::vec4(cone.apex, 1.0f));
  if (!(cone.cutoff < 1.0f) || !(len > 0.0f) || !std::isfinite(len)) {
    ci.cone_axis = glm::vec3(0.0f);
    ci.cone_cutoff = 1.0f;
    return;
  }
  ci.cone_axis = axis / len;
  ci.cone_cutoff = std::min(1.0f, cone.cutoff + transformed_cone_slack);
}

// The world cone of a local cone under any invertible affine matrix (shear and non-uniform
// scale too), conservative. A meshoptimizer cone says: every triangle's unit normal n is within
// theta of the axis d (cutoff = sin theta) and the apex lies behind every triangle's plane; a
// cluster is back-facing from any eye e with dot(normalize(apex - e), d) >= cutoff. Under
// x -> A x + b the front normal maps to B n with B = A^-T (with mirroring the renderer flips the
// winding, which this already accounts for), and "behind the plane" is kept: (A p - A a) . B n =
// (p - a) . n, so the apex maps with the matrix. For n = cos(phi) d + sin(phi) t (t a unit vector
// orthogonal to d, phi <= theta) the angle to B d obeys tan <= tan(phi) s / (|B d| - tan(phi) s)
// with s >= the largest singular value of B (|B t| <= s): here s = the Frobenius norm of B, so
// the world half-angle is atan(k / (1 - k)), k = tan(theta) s / |B d|, and the cone cannot cull
// once k >= 1. Computed in double; the cutoff widened by the same slack as similarities.
void transform_cone_affine(const CullUnits::LocalCone& cone, const glm::mat4& w, ClusterInfo& ci) noexcept {
  const glm::dmat3 a(w);
  ci.cone_apex = glm::vec3(w * glm::vec4(cone.apex, 1.0f));
  ci.cone_axis = glm::vec3(0.0f);
  ci.cone_cutoff = 1.0f;
  const double det = glm::determinant(a);
  if (!(cone.cutoff < 1.0f) || !(std::fabs(det) > 0.0) || !std::isfinite(det)) return;
  const glm::dmat3 b = glm::transpose(glm::inverse(a));
  const glm::dvec3 axis = b * glm::dvec3(cone.axis);
  const double len = glm::length(axis);
  double s2 = 0.0;
  for (int c = 0; c < 3; ++c) s2 += glm::dot(b[c], b[c]);
  const double cutoff = std::max(0.0, static_cast<double>(cone.cutoff));
  const double tan_theta = cutoff / std::sqrt(std::max(1e-300, 1.0 - cutoff * cutoff));
  const double k = tan_theta * std::sqrt(s2) / len;
  if (!(len > 0.0) || !std::isfinite(k) || !(k < 1.0)) return;
  const double tan_world = k / (1.0 - k);
  const double sin_world = tan_world / std::sqrt(1.0 + tan_world * tan_world);
  ci.cone_axis = glm::vec3(axis / len);
  ci.cone_cutoff = static_cast<float>(std::min(1.0, sin_world + static_cast<double>(transformed_cone_slack)));
}

}  // namespace

bool is_similarity(const glm::mat3& a) noexcept {
  const glm::mat3 g = glm::transpose(a) * a;
  const float s2 = (g[0][0] + g[1][1] + g[2][2]) / 3.0f;
  if (!(s2 > 0.0f) || !std::isfinite(s2)) return false;
  const float tol = similarity_tolerance * s2;
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) {
      if (std::fabs(g[c][r] - (c == r ? s2 : 0.0f)) > tol) return false;
    }
  }
  return true;
}

void place_cluster(const CullUnits& u, std::uint32_t lc, const glm::mat4& w, bool similar,
                   ClusterInfo& ci) noexcept {
  ci.aabb = transform(u.local_cluster_aabb[lc], w);
  ci.sphere = transform(u.local_cluster_sphere[lc], w);
  if (similar) {
    transform_cone(u.local_cone[lc], w, ci);
  } else {
    transform_cone_affine(u.local_cone[lc], w, ci);
  }
}

void build_units(const Scene& scene, const ClusterConfig& cfg, CullUnits& u) {
  if (cfg.enabled) {
    if (cfg.max_triangles < 1 || cfg.max_triangles > 512 || cfg.max_triangles % 4 != 0) {
      throw std::invalid_argument(
          "ClusterConfig::max_triangles must be in [4, 512] and a multiple of 4 (got " +
          std::to_string(cfg.max_triangles) + ")");
    }
    if (cfg.max_vertices < 3 || cfg.max_vertices > 255) {
      throw std::invalid_argument("ClusterConfig::max_vertices must be in [3, 255] (got " +
                                  std::to_string(cfg.max_vertices) + ")");
    }
    if (!(cfg.cone_weight >= 0.0f && cfg.cone_weight <= 1.0f)) {
      throw std::invalid_argument("ClusterConfig::cone_weight must be in [0, 1]");
    }
  }
  const SceneGraph& g = scene.graph;
  // Mesh-local clusters.
  u.mesh_prim_begin.assign(1, 0);
  u.mesh_cluster_first.assign(1, 0);
  for (std::size_t m = 0; m < scene.meshes.size(); ++m) {
    const Mesh& mesh = scene.meshes[m];
    const auto first_local = static_cast<std::uint32_t>(u.local_primitive.size());
    // A clustered object is culled when all of its clusters are, so once one primitive of a mesh
    // is clustered every primitive with triangles must be too: a small primitive left out of the
    // clusters would be culled with the others while it is still in view.
    const MeshClustering choice = cfg.per_mesh.empty() ? MeshClustering::automatic : cfg.per_mesh[m];
    const std::size_t min_triangles = choice == MeshClustering::always ? 1 : cfg.min_triangles;
    const bool cluster_mesh =
        cfg.enabled && choice != MeshClustering::never &&
        std::any_of(mesh.primitives.begin(), mesh.primitives.end(), [&](const Primitive& q) {
          return q.triangle_count() >= std::max<std::size_t>(1, min_triangles) && !q.positions.empty();
        });
    for (std::size_t p = 0; p < mesh.primitives.size(); ++p) {
      const Primitive& prim = mesh.primitives[p];
      u.prim_triangles.push_back(static_cast<std::uint32_t>(prim.triangle_count()));
      if (cluster_mesh && prim.triangle_count() > 0 && !prim.positions.empty()) {
        u.prim_tri_begin.push_back(static_cast<std::uint32_t>(u.tri_cluster.size()));
        cluster_primitive(prim, static_cast<std::uint32_t>(p), cfg, u, first_local);
      } else {
        u.prim_tri_begin.push_back(no_index);
      }
    }
    u.mesh_prim_begin.push_back(static_cast<std::uint32_t>(u.prim_tri_begin.size()));
    u.mesh_cluster_first.push_back(static_cast<std::uint32_t>(u.local_primitive.size()));
  }
  u.local_index_begin.push_back(static_cast<std::uint32_t>(u.local_indices.size()));
  build_occluder_adjacency(scene, u);
  build_local_cluster_data(scene, u);

  // Objects and their clusters in world space.
  u.object_of_node.assign(g.size(), no_index);
  std::vector<glm::vec3> world;
  std::vector<std::uint32_t> flipped;
  u.cluster_begin.push_back(0);
  for (NodeId n = 0; n < g.size(); ++n) {
    const std::int32_t mi = g.mesh(n);
    if (mi == no_mesh || mi < 0 || static_cast<std::size_t>(mi) >= scene.meshes.size()) continue;
    const auto obj = static_cast<std::uint32_t>(u.node.size());
    u.object_of_node[n] = obj;
    u.node.push_back(n);
    u.object_mesh.push_back(mi);
    const BoundingVolumes& b = g.own_bounds(n);
    for (float v : {b.aabb.min.x, b.aabb.min.y, b.aabb.min.z, b.aabb.max.x, b.aabb.max.y, b.aabb.max.z}) {
      if (!b.aabb.empty() && !std::isfinite(v)) {
        throw std::invalid_argument("node " + std::to_string(n) + " ('" + g.name(n) +
                                    "') has non-finite bounds");
      }
    }
    u.aabb.push_back(b.aabb);
    u.local_aabb.push_back(g.mesh_bounds(mi).aabb);
    u.world.push_back(g.world(n));
    push_soa(u.cx, u.cy, u.cz, u.ex, u.ey, u.ez, b.aabb);
    const Mesh& mesh = scene.meshes[static_cast<std::size_t>(mi)];
    u.triangles.push_back(static_cast<std::uint32_t>(mesh.triangle_count()));
    u.cell.push_back(no_index);
    const glm::mat4& w = g.world(n);
    const bool mirror = glm::determinant(glm::mat3(w)) < 0.0f;
    // A similarity (rotation, uniform scale, mirroring) transforms the mesh's shared local cones;
    // any other matrix recomputes each cluster's cone from its world-space triangles.
    const bool similar = is_similarity(glm::mat3(w));
    const std::uint32_t lc0 = u.mesh_cluster_first[static_cast<std::size_t>(mi)];
    const std::uint32_t lc1 = u.mesh_cluster_first[static_cast<std::size_t>(mi) + 1];
    std::uint32_t world_prim = no_index;
    for (std::uint32_t lc = lc0; lc < lc1; ++lc) {
      const std::uint32_t p = u.local_primitive[lc];
      const Primitive& prim = mesh.primitives[p];
      const std::uint32_t i0 = u.local_index_begin[lc], i1 = u.local_index_begin[lc + 1];
      if (!similar && world_prim != p) {
        world.resize(prim.positions.size());
        for (std::size_t i = 0; i < prim.positions.size(); ++i)
          world[i] = glm::vec3(w * glm::vec4(prim.positions[i], 1.0f));
        world_prim = p;
      }
      ClusterInfo ci;
      ci.object = obj;
      ci.primitive = p;
      ci.triangle_count = (i1 - i0) / 3;
      place_cluster(u, lc, w, similar, ci);
      if (!ci.aabb.empty() &&
          !(std::isfinite(ci.aabb.min.x) && std::isfinite(ci.aabb.min.y) && std::isfinite(ci.aabb.min.z) &&
            std::isfinite(ci.aabb.max.x) && std::isfinite(ci.aabb.max.y) && std::isfinite(ci.aabb.max.z) &&
            std::isfinite(ci.sphere.radius))) {
        throw std::invalid_argument("node " + std::to_string(n) + " ('" + g.name(n) +
                                    "'): cluster bounds are not finite (the world matrix overflows float)");
      }
      if (!similar) {
        // Normal cone from the world-space triangles with the winding the renderer treats as
        // front-facing (a mirroring instance flips it, as in glTF).
        flipped.assign(u.local_indices.begin() + i0, u.local_indices.begin() + i1);
        if (mirror) {
          for (std::size_t t = 0; t + 2 < flipped.size(); t += 3) std::swap(flipped[t + 1], flipped[t + 2]);
        }
        const meshopt_Bounds mb = meshopt_computeClusterBounds(flipped.data(), flipped.size(), &world[0].x,
                                                               world.size(), sizeof(glm::vec3));
        ci.cone_apex = glm::vec3(mb.cone_apex[0], mb.cone_apex[1], mb.cone_apex[2]);
        ci.cone_axis = glm::vec3(mb.cone_axis[0], mb.cone_axis[1], mb.cone_axis[2]);
        ci.cone_cutoff = mb.cone_cutoff;
      }
      ci.backface_safe = prim.backface_safe && !prim.double_sided;
      ci.solid = prim.solid;
      u.cluster_local.push_back(lc);
      push_soa(u.kcx, u.kcy, u.kcz, u.kex, u.key, u.kez, ci.aabb);
      u.clusters.push_back(ci);
    }
    u.cluster_begin.push_back(static_cast<std::uint32_t>(u.clusters.size()));
  }
}

void assign_cells(const Scene& scene, CullUnits& u) {
  for (std::size_t c = 0; c < scene.cells.size(); ++c) {
    const Cell& cell = scene.cells[c];
    if (cell.bounds.empty()) continue;
    const glm::vec3 pad = 1e-4f * (glm::abs(cell.bounds.min) + glm::abs(cell.bounds.max) + glm::vec3(1.0f));
    const Aabb grown{cell.bounds.min - pad, cell.bounds.max + pad};
    for (NodeId n : cell.nodes) {
      if (n >= u.object_of_node.size()) continue;
      const std::uint32_t o = u.object_of_node[n];
      if (o == no_index) continue;
      // Geometry reaching outside the cell could be seen through another cell's openings: such an
      // object is left to the frustum stage (conservative).
      if (!u.aabb[o].empty() && !contains(grown, u.aabb[o])) continue;
      u.cell[o] = u.cell[o] == no_index ? static_cast<std::uint32_t>(c) : no_index - 1u;  // twice: ambiguous
    }
  }
  for (auto& c : u.cell) {
    if (c == no_index - 1u) c = no_index;
  }
  // Geometry on a shared cell boundary (a wall face coplanar with the neighbour's boundary) is
  // seen from both cells, also by a camera whose near plane lies inside the wall: an object is
  // tested against the frusta of every cell its box touches.
  u.touch_begin.assign(1, 0);
  u.touch_cells.clear();
  std::vector<BoxPrimitive> cell_boxes;
  for (std::size_t c = 0; c < scene.cells.size(); ++c) {
    const Aabb& b = scene.cells[c].bounds;
    if (b.empty()) continue;
    const glm::vec3 pad = 1e-4f * (glm::abs(b.min) + glm::abs(b.max) + glm::vec3(1.0f));
    cell_boxes.push_back({static_cast<PrimitiveId>(c), Aabb{b.min - pad, b.max + pad}});
  }
  const Bvh bvh = cell_boxes.empty() ? Bvh() : Bvh::build(cell_boxes);
  QueryScratch scratch;
  for (std::size_t o = 0; o < u.cell.size(); ++o) {
    if (u.cell[o] != no_index && !cell_boxes.empty()) {
      bvh.overlap(
          u.aabb[o], [&](PrimitiveId id) { u.touch_cells.push_back(id); }, scratch);
    }
    u.touch_begin.push_back(static_cast<std::uint32_t>(u.touch_cells.size()));
  }
}

void build_graph_hierarchy(const Scene& scene, const CullUnits& u, GraphHierarchy& h) {
  const SceneGraph& g = scene.graph;
  const std::size_t n = g.size();
  h.skip.resize(n);
  h.depth.resize(n);
  h.object.resize(n);
  h.object_begin.resize(n + 1);
  h.sub_sphere.resize(n), h.own_sphere.resize(n);
  h.sub_aabb.resize(n), h.own_aabb.resize(n);
  h.sub_obb.resize(n), h.own_obb.resize(n);
  h.preorder_objects.clear();
  h.max_depth = 0;
  std::vector<std::pair<NodeId, std::uint32_t>> stack;  // node, preorder position once entered
  std::vector<NodeId> order;
  order.reserve(n);
  std::uint32_t pos = 0;
  // Iterative preorder; subtree end recorded when a node's children are exhausted.
  struct Frame {
    NodeId node;
    std::uint32_t pos;
    NodeId child;
  };
  std::vector<Frame> frames;
  auto enter = [&](NodeId node, std::uint32_t depth) {
    const std::uint32_t p = pos++;
    h.depth[p] = static_cast<std::uint16_t>(std::min<std::uint32_t>(depth, 65535u));
    h.max_depth = std::max(h.max_depth, depth);
    h.object[p] = u.object_of_node[node];
    h.object_begin[p] = static_cast<std::uint32_t>(h.preorder_objects.size());
    if (h.object[p] != no_index) h.preorder_objects.push_back(h.object[p]);
    const BoundingVolumes& sb = g.subtree_bounds(node);
    const BoundingVolumes& ob = g.own_bounds(node);
    h.sub_sphere[p] = sb.sphere, h.sub_aabb[p] = sb.aabb, h.sub_obb[p] = sb.obb;
    h.own_sphere[p] = ob.sphere, h.own_aabb[p] = ob.aabb, h.own_obb[p] = ob.obb;
    frames.push_back({node, p, g.first_child(node)});
  };
  for (NodeId r = 0; r < n; ++r) {
    if (g.parent(r) != invalid_node) continue;
    enter(r, 0);
    while (!frames.empty()) {
      Frame& f = frames.back();
      if (f.child != invalid_node) {
        const NodeId c = f.child;
        f.child = g.next_sibling(c);
        enter(c, static_cast<std::uint32_t>(frames.size()));
      } else {
        h.skip[f.pos] = pos;
        frames.pop_back();
      }
    }
  }
  h.object_begin[n] = static_cast<std::uint32_t>(h.preorder_objects.size());
  // Positions never reached (cannot happen for a valid graph) are given empty subtrees.
  for (std::uint32_t p = pos; p < n; ++p)
    h.skip[p] = p + 1, h.object[p] = no_index, h.object_begin[p] = h.object_begin[n];
  (void)stack;
  (void)order;
}

void build_portal_graph(const Scene& scene, PortalGraph& pg) {
  const std::size_t cells = scene.cells.size();
  pg.cell_bounds.clear();
  for (const Cell& c : scene.cells) pg.cell_bounds.push_back(c.bounds);
  std::vector<std::vector<PortalGraph::Link>> per_cell(cells);
  pg.polygon_begin.assign(1, 0);
  for (std::size_t p = 0; p < scene.portals.size(); ++p) {
    const Portal& portal = scene.portals[p];
    glm::vec3 normal(0.0f), centre(0.0f);
    const std::size_t k = portal.polygon.size();
    for (std::size_t i = 0; i < k; ++i) {
      const glm::vec3& a = portal.polygon[i];
      const glm::vec3& b = portal.polygon[(i + 1) % k];
      normal += glm::vec3((a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x),
                          (a.x - b.x) * (a.y + b.y));  // Newell
      centre += a;
    }
    pg.polygon_points.insert(pg.polygon_points.end(), portal.polygon.begin(), portal.polygon.end());
    pg.polygon_begin.push_back(static_cast<std::uint32_t>(pg.polygon_points.size()));
    const float len = glm::length(normal);
    if (k > 0) centre /= static_cast<float>(k);
    pg.portal_plane.push_back(len > 0.0f ? glm::vec4(normal / len, -glm::dot(normal / len, centre))
                                         : glm::vec4(0.0f));
    const std::uint32_t a = portal.cells[0], b = portal.cells[1];
    // A portal with bad cell indices joins nothing; a degenerate polygon is kept and traversed
    // without narrowing the frustum (conservative).
    if (a >= cells || b >= cells || a == b) continue;
    per_cell[a].push_back({static_cast<std::uint32_t>(p), b});
    per_cell[b].push_back({static_cast<std::uint32_t>(p), a});
  }
  pg.cell_portal_begin.assign(1, 0);
  pg.links.clear();
  for (auto& v : per_cell) {
    pg.links.insert(pg.links.end(), v.begin(), v.end());
    pg.cell_portal_begin.push_back(static_cast<std::uint32_t>(pg.links.size()));
  }
}

}  // namespace cullkit::detail
