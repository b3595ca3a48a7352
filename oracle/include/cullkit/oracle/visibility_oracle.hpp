#pragma once
// The visibility half of the oracle: Embree casts one primary ray through the centre of every
// pixel of the final image (same view matrix, same resolution) and records which object and
// which cluster each pixel sees first. The set of objects (clusters) seen by at least one pixel
// is the true visible set that a conservative culler must keep.
//
// Rays: the pixel centre (i + 0.5, j + 0.5) maps to NDC (x, y) as in raster/camera.hpp (y down);
// the ray starts where it crosses the near plane (unprojected NDC z_near) and ends at the far
// plane (or infinity for an infinite far plane), so it sees exactly what a rasterizer clipping
// at the near plane would. Every triangle is opaque and two-sided for the oracle.
#include <cullkit/culling/culler.hpp>
#include <cullkit/culling/view.hpp>
#include <cullkit/oracle/embree_scene.hpp>
#include <cullkit/scene/scene.hpp>

#include <cstdint>
#include <span>
#include <vector>

namespace cullkit {

/// Per-pixel first hits of one view (row-major, row 0 at the top).
struct VisibilityImage {
  static constexpr std::uint32_t none = 0xffffffffu;  ///< Background / unclustered.
  int width{0};                                       ///< Pixels.
  int height{0};                                      ///< Pixels.
  std::vector<std::uint32_t> object;                  ///< Culler object index seen by each pixel, or none.
  std::vector<std::uint32_t> cluster;  ///< Culler cluster index, or none (object not clustered).
  std::vector<float> depth;            ///< Ray distance from the eye-side start (world units), inf = none.
};

/// Outcome of comparing a cull result with the oracle for one view.
struct VisibilityComparison {
  std::uint64_t objects{0};                  ///< Objects in the scene.
  std::uint64_t oracle_visible{0};           ///< Objects seen by at least one pixel.
  std::uint64_t kept{0};                     ///< Objects the culler kept.
  std::uint64_t false_culls{0};              ///< Objects seen by the oracle but culled.
  std::uint64_t clusters_oracle_visible{0};  ///< Clusters seen by at least one pixel.
  std::uint64_t cluster_false_culls{0};      ///< Clusters seen but culled (object kept or not).
  std::uint64_t false_culls_by_reason[5]{};  ///< False culls per CullReason.
  /// culled / (objects - oracle_visible): 1 = as tight as possible, 0 = nothing culled; 1 when
  /// every object is visible.
  [[nodiscard]] double tightness() const noexcept;
};

/// Parameters of the seeded random cameras used by `cullkit validate` and the tests.
struct RandomViewParams {
  std::size_t count{16};  ///< Views.
  std::uint64_t seed{1};  ///< PRNG seed (same seed, same views on every machine).
  int width{64};          ///< Viewport width, pixels.
  int height{48};         ///< Viewport height, pixels.
  float fovy{1.0f};       ///< Vertical field of view, radians.
};

/// Seeded cameras: even views at uniform points inside `bounds` looking in uniform directions;
/// odd views along straight paths through the box (eye on the segment, looking along it).
/// Every 3rd view uses reversed-Z, every 4th an infinite far plane; near = 1e-3 of the diagonal
/// (at least 1e-3), far = 4 diagonals. Degenerate bounds give views around the origin.
[[nodiscard]] std::vector<View> random_views(const Aabb& bounds, const RandomViewParams& params);

/// Embree ground truth for a scene and the culler built over it (object and cluster numbering).
class VisibilityOracle {
 public:
  /// Builds the Embree scene from every mesh instance; scene and culler must outlive the oracle.
  VisibilityOracle(const Scene& scene, const Culler& culler);

  /// Casts width x height primary rays (packets of 8) and fills `image` (resized as needed).
  /// Returns false for an invalid view.
  bool render(const View& view, VisibilityImage& image) const;
  /// Marks the objects (and clusters, when the span is non-empty) seen in `image` (0/1 bytes).
  void visible_sets(const VisibilityImage& image, std::span<std::uint8_t> objects,
                    std::span<std::uint8_t> clusters) const;
  /// Compares culler outputs with the oracle's visible sets.
  [[nodiscard]] VisibilityComparison compare(const VisibilityImage& image, const CullOutputs& outputs) const;
  /// The underlying Embree scene.
  [[nodiscard]] const EmbreeScene& embree() const noexcept { return embree_; }

 private:
  const Scene* scene_;
  const Culler* culler_;
  EmbreeScene embree_;
  std::vector<std::uint32_t> node_to_object_;
};

}  // namespace cullkit
