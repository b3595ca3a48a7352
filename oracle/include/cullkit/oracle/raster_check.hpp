#pragma once
// Per-pixel comparison of the depth-only rasterizer with Embree rays through pixel centres.
// Used by tests/raster/test_raster_vs_embree.cpp and `cullkit raster --compare-embree`; engines
// can run the same check on their own scenes.
//
// Contract:
//  - A pixel agrees when both miss, or both hit and |d_raster - d_oracle| <= 1e-3 d_oracle +
//    1e-6 scene diagonal, d = view depth (the rasterizer's NDC z mapped back through the
//    projection, Embree's t along a ray whose t is view depth).
//  - A pixel is on a silhouette when it or one of its 8 neighbours differs from it in the oracle
//    by hit/miss, by object (mesh-instance node), or by a depth discontinuity (view depths
//    differing by more than 2 % of the nearer, or a neighbour's depth being far off the plane
//    predicted by the opposite neighbour, i.e. a crease).
#include <cullkit/oracle/embree_scene.hpp>
#include <cullkit/oracle/oracle_range.hpp>
#include <cullkit/raster/camera.hpp>
#include <cullkit/raster/depth_rasterizer.hpp>
#include <cullkit/scene/scene.hpp>

#include <glm/glm.hpp>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace cullkit {

/// Result of comparing views.
struct RasterOracleComparison {
  std::uint64_t views{0};                    ///< Views compared.
  std::uint64_t pixels{0};                   ///< Pixels compared.
  std::uint64_t agree{0};                    ///< Pixels that agree.
  std::uint64_t disagree_off_silhouette{0};  ///< Disagreeing pixels not on a silhouette.
  std::uint64_t covered{0};                  ///< Pixels the oracle hit.
  /// agree / pixels.
  [[nodiscard]] double agree_fraction() const { return pixels ? double(agree) / double(pixels) : 1.0; }
};

/// World-space triangles of every mesh instance (the same flattening as EmbreeScene::from_scene).
inline std::vector<glm::vec3> world_triangles(const Scene& scene) {
  std::vector<glm::vec3> out;
  for (NodeId n : scene.mesh_instances()) {
    const glm::mat4& m = scene.graph.world(n);
    const Mesh& mesh = scene.meshes[std::size_t(scene.graph.mesh(n))];
    for (const Primitive& p : mesh.primitives) {
      for (std::uint32_t i : p.indices) out.push_back(glm::vec3(m * glm::vec4(p.positions[i], 1.0f)));
    }
  }
  return out;
}

/// Seeded view `k` of a scene box: eyes on a sphere of 0.4..1.3 box radii around the centre
/// (some inside the scene), looking at a point near the centre; 60 degree fov.
inline Camera seeded_view(const Aabb& box, int k, float aspect, std::uint32_t seed = 1234) {
  std::mt19937 rng(seed + 7919u * std::uint32_t(k));
  std::uniform_real_distribution<float> u(-1.0f, 1.0f), r(0.4f, 1.3f);
  const glm::vec3 c = 0.5f * (box.min + box.max);
  const float radius = std::max(0.5f * glm::length(box.max - box.min), 1e-3f);
  glm::vec3 dir;
  do dir = glm::vec3(u(rng), u(rng), u(rng));
  while (glm::length(dir) < 0.2f || glm::length(dir) > 1.0f);
  const glm::vec3 eye = c + glm::normalize(dir) * radius * r(rng);
  const glm::vec3 target = c + 0.25f * radius * glm::vec3(u(rng), u(rng), u(rng));
  const glm::vec3 up =
      std::abs(glm::normalize(target - eye).y) > 0.95f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
  Camera cam = Camera::look_at(eye, target, up);
  cam.set_perspective(1.0471976f, aspect, radius * 1e-3f, radius * 10.0f);
  return cam;
}

/// Renders `views` seeded views at width x height and compares every pixel with Embree. Throws
/// std::out_of_range when a view's rays leave the oracle's range (oracle_range.hpp).
inline RasterOracleComparison compare_with_embree(const Scene& scene, const EmbreeScene& oracle, int views,
                                                  int width, int height, std::uint32_t seed = 1234) {
  RasterOracleComparison out;
  const SceneStats stats = compute_stats(scene);
  const float diag = glm::length(stats.bounds.max - stats.bounds.min);
  const std::vector<glm::vec3> world = world_triangles(scene);
  std::vector<glm::vec4> clip(world.size());
  const std::size_t n = std::size_t(width) * std::size_t(height);
  std::vector<float> depth(n);
  std::vector<Ray> rays(n);
  std::vector<OracleHit> hits(n);
  std::vector<float> oracle_depth(n);
  std::vector<std::uint32_t> oracle_node(n);
  DepthRasterizer raster;
  for (int k = 0; k < views; ++k) {
    const Camera cam = seeded_view(stats.bounds, k, float(width) / float(height), seed);
    (void)transform_to_clip(world, cam.view_projection(), clip);
    std::fill(depth.begin(), depth.end(), 1.0f);
    DepthRasterOptions o;  // no culling: Embree hits both faces
    (void)raster.render(clip, depth, width, height, o);
    const Viewport vp{width, height, true};
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x)
        rays[std::size_t(y) * width + x] = cam.ray_through_ndc(vp.pixel_centre_ndc(x, y));
    require_oracle_rays(rays, "compare_with_embree");  // never a vacuous pass on untraceable rays
    oracle.intersect16(rays, hits);
    for (std::size_t i = 0; i < n; ++i) {
      oracle_depth[i] = hits[i].hit() ? hits[i].t : -1.0f;
      oracle_node[i] = hits[i].hit() ? oracle.triangle_ref(hits[i].triangle).node : 0xfffffffeu;
    }
    auto silhouette = [&](int x, int y) {
      const std::size_t i = std::size_t(y) * width + x;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = x + dx, ny = y + dy;
          if (nx < 0 || ny < 0 || nx >= width || ny >= height) continue;
          const std::size_t j = std::size_t(ny) * width + nx;
          if (oracle_node[j] != oracle_node[i]) return true;
          if (oracle_depth[i] < 0.0f || oracle_depth[j] < 0.0f) continue;
          if (std::abs(oracle_depth[j] - oracle_depth[i]) >
              0.02f * std::min(oracle_depth[i], oracle_depth[j]))
            return true;
          // Crease: the depth at j is off the line through i and its opposite neighbour.
          const int ox = x - dx, oy = y - dy;
          if ((dx != 0 || dy != 0) && ox >= 0 && oy >= 0 && ox < width && oy < height) {
            const std::size_t o2 = std::size_t(oy) * width + ox;
            if (oracle_depth[o2] >= 0.0f && oracle_node[o2] == oracle_node[i]) {
              const float predicted = 2.0f * oracle_depth[i] - oracle_depth[o2];
              if (std::abs(predicted - oracle_depth[j]) > 0.002f * oracle_depth[i]) return true;
            }
          }
        }
      return false;
    };
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        const std::size_t i = std::size_t(y) * width + x;
        const bool r_hit = depth[i] != 1.0f;
        const bool o_hit = oracle_depth[i] >= 0.0f;
        bool agree = r_hit == o_hit;
        if (agree && r_hit) {
          const float d = cam.view_depth_from_ndc(depth[i]);
          agree = std::abs(d - oracle_depth[i]) <= 1e-3f * oracle_depth[i] + 1e-6f * diag;
        }
        ++out.pixels;
        out.covered += o_hit;
        if (agree) {
          ++out.agree;
        } else if (!silhouette(x, y)) {
          ++out.disagree_off_silhouette;
        }
      }
    ++out.views;
  }
  return out;
}

}  // namespace cullkit
