#pragma once
// Embree 3 as the independent ray-query oracle: the ground truth our indices, rasterizer and
// culler are tested against. Each EmbreeScene owns its own RTCDevice (no global state); queries
// are const and safe from many threads.
#include <cullkit/scene/ray.hpp>
#include <cullkit/scene/scene.hpp>

#include <glm/glm.hpp>

#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <vector>

namespace cullkit {

/// Closest-hit result of an oracle ray.
struct OracleHit {
  static constexpr std::uint32_t none = 0xffffffffu;  ///< No hit.
  float t{std::numeric_limits<float>::infinity()};    ///< Ray parameter (units of |direction|).
  std::uint32_t triangle{none};  ///< Global triangle id (see EmbreeScene::triangle_ref()).
  float u{0.0f};                 ///< Barycentric of vertex 1.
  float v{0.0f};                 ///< Barycentric of vertex 2.
  glm::vec3 normal{0.0f};        ///< Geometric normal (unnormalised, Embree's Ng).

  /// True when something was hit.
  [[nodiscard]] bool hit() const noexcept { return triangle != none; }
};

/// Where a global triangle id comes from.
struct TriangleRef {
  NodeId node{invalid_node};        ///< Mesh instance node (invalid_node for raw triangle sets).
  std::uint32_t primitive{0};       ///< Primitive index inside the node's mesh.
  std::uint32_t local_triangle{0};  ///< Triangle index inside that primitive.
};

/// An Embree scene (flattened world-space triangles), built once, queried many times.
/// Building throws (std::invalid_argument / std::out_of_range / std::length_error /
/// std::runtime_error with a message naming the problem) on NaN/Inf vertices, vertices outside
/// the traceable range (|coordinate| > kOracleMaxCoordinate = 1e12, oracle_range.hpp),
/// out-of-range indices, more than 2^32-2 triangles or an Embree error. Queries never throw: a
/// ray outside the oracle's range (oracle_ray_in_range(): a NaN/Inf or too large component, a
/// zero direction, tmin < 0 or tmin > tmax) misses without reaching Embree; checks that compare
/// against the oracle call require_oracle_rays() first so such rays cannot pass vacuously. Degenerate
/// triangles are kept (ids stay 1:1) but never hit. Both faces are hit (no backface culling).
class EmbreeScene {
 public:
  /// Builds from a raw world-space triangle list; global triangle id = index / 3. Empty input
  /// gives a scene every ray misses.
  static EmbreeScene from_triangles(std::span<const glm::vec3> positions,
                                    std::span<const std::uint32_t> indices);
  /// Builds from every mesh instance of a scene (world transforms applied). Global ids run over
  /// instances in node order, then primitives, then triangles.
  static EmbreeScene from_scene(const Scene& scene);

  /// Follows motion (docs/oracle.md, "Moving scenes"): re-flattens the scene's current world
  /// vertices (after SceneGraph::update(), with deformed meshes rewritten, e.g. by animate()),
  /// writes them into Embree's vertex buffer and recommits (rtcUpdateGeometryBuffer,
  /// rtcCommitGeometry, rtcCommitScene: Embree rebuilds its BVH over the moved vertices). The
  /// scene must have the instances and triangle counts it was built from (triangle ids stay);
  /// throws std::invalid_argument otherwise or for a graph needing update(), and as from_scene()
  /// for vertices outside the range, leaving the previous geometry in place.
  void update(const Scene& scene);

  EmbreeScene(EmbreeScene&&) noexcept;
  EmbreeScene& operator=(EmbreeScene&&) noexcept;
  ~EmbreeScene();

  /// Closest hit along the ray within [tmin, tmax].
  [[nodiscard]] OracleHit intersect(const Ray& ray) const;
  /// True when anything is hit within [tmin, tmax].
  [[nodiscard]] bool occluded(const Ray& ray) const;
  /// Closest hits of many rays, in packets of 8 (rtcIntersect8); hits.size() == rays.size().
  void intersect8(std::span<const Ray> rays, std::span<OracleHit> hits) const;
  /// Closest hits of many rays, in packets of 16 (rtcIntersect16).
  void intersect16(std::span<const Ray> rays, std::span<OracleHit> hits) const;
  /// Closest hits of many rays through Embree's ray-stream API (rtcIntersect1M, incoherent
  /// flag: Embree's own batch path for unrelated rays); throws std::invalid_argument when
  /// hits.size() != rays.size().
  void intersect_stream(std::span<const Ray> rays, std::span<OracleHit> hits) const;
  /// Number of triangles.
  [[nodiscard]] std::size_t triangle_count() const noexcept;
  /// Source of a global triangle id.
  [[nodiscard]] TriangleRef triangle_ref(std::uint32_t triangle) const noexcept;
  /// Milliseconds the BVH build took.
  [[nodiscard]] double build_ms() const noexcept;
  /// The flattened world-space vertices Embree traces (build our own indices over the same data).
  [[nodiscard]] std::span<const glm::vec3> positions() const noexcept;
  /// The flattened triangle list, 3 indices into positions() per global triangle id.
  [[nodiscard]] std::span<const std::uint32_t> indices() const noexcept;

 private:
  struct Impl;
  explicit EmbreeScene(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace cullkit
