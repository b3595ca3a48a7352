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
  std::size_t count{16};          ///< Views.
  std::uint64_t seed{1};          ///< PRNG seed (same seed, same views on every machine).
  int width{64};                  ///< Viewport width, pixels.
  int height{48};                 ///< Viewport height, pixels.
  float fovy{1.0f};               ///< Vertical field of view, radians.
  float eye_height{1.7f};         ///< Walk views: eye height above the floor (world units = metres).
  std::uint32_t max_redraws{32};  ///< Redraws of a view whose eye is in or near a closed mesh.
};

/// How a random view was drawn.
enum class RandomViewKind : std::uint8_t {
  point,  ///< Eye uniform in the scene bounds, uniform direction.
  path,   ///< Eye on a straight segment between two uniform points, looking along it.
  walk,   ///< Eye at eye height above the floor, looking nearly horizontally along a straight walk.
};

/// One seeded view and how it was made (the record the tests and tools can inspect).
struct RandomView {
  View view;                                   ///< The camera (perspective).
  RandomViewKind kind{RandomViewKind::point};  ///< How the eye and direction were drawn.
  glm::vec3 direction{0.0f, 0.0f, -1.0f};      ///< Unit view direction.
  float near_plane{0.0f};                      ///< Near-plane distance (world units).
  float far_plane{0.0f};                       ///< Far-plane distance (+inf for an infinite far plane).
  float floor{0.0f};                           ///< Walk views: height of the floor below the eye.
  std::uint32_t redraws{0};  ///< Draws rejected because the eye was in or near a closed mesh.
  /// True when every one of 1 + max_redraws draws put the eye inside a closed mesh (or nearer to
  /// its surface than the near-plane rectangle's corners): the last draw is kept and reported.
  bool eye_in_closed_mesh{false};
};

/// Near-plane distance of the random views: 0.2 m (a first-person camera's near plane; glTF and
/// the generators use metres), clamped to [1e-5 diag, max(1e-5 diag, min(1e-2 diag, small))] with
/// diag the bounds' diagonal and `small` the median of the objects' largest box extents (+inf
/// without objects). The upper clamp keeps the near plane no deeper than a typical object and
/// within 1% of the scene's extent (scenes of small objects, or not modelled in metres); the lower
/// clamp keeps it more than ~100 float ulps of the scene's coordinates away from the eye.
[[nodiscard]] float random_view_near(const Aabb& bounds, float small_object) noexcept;

/// Seeded cameras through a scene, cycling point / path / walk views (view i is kind i % 3; odd
/// views use reversed-Z, every 4th (i % 4 == 3) an infinite far plane, the others far = 4
/// diagonals; near = random_view_near()). Walk views: the eye stands eye_height (at most 3/4 of
/// the scene's height) above the floor below it (the highest object-box top under the eye that
/// lies at most eye_height above the scene's lowest point, else the scene's bottom), looking
/// within 0.1 rad of horizontal. A draw whose eye lies inside a closed mesh (ray parity on its
/// world triangles, majority of three directions) or nearer to such a mesh's surface than the
/// near-plane rectangle's corners is re-drawn from the same PRNG stream, at most max_redraws
/// times; after that it is kept and reported (RandomView::eye_in_closed_mesh).
[[nodiscard]] std::vector<RandomView> random_view_records(const Scene& scene, const RandomViewParams& params);
/// The views of random_view_records(scene, params).
[[nodiscard]] std::vector<View> random_views(const Scene& scene, const RandomViewParams& params);
/// The same cameras for a bare box (no objects: no closed-mesh test, walk floors at bounds.min.y,
/// near clamped by the diagonal only). Degenerate bounds give views around the origin.
[[nodiscard]] std::vector<View> random_views(const Aabb& bounds, const RandomViewParams& params);

/// Embree ground truth for a scene and the culler built over it (object and cluster numbering).
class VisibilityOracle {
 public:
  /// Builds the Embree scene from every mesh instance; scene and culler must outlive the oracle.
  /// Throws as EmbreeScene::from_scene() (std::out_of_range beyond the oracle's range).
  VisibilityOracle(const Scene& scene, const Culler& culler);

  /// Follows a moving scene: EmbreeScene::update() on the scene given at construction, and
  /// `culler` (rebuilt or updated for this frame, over the same scene) for the numbering.
  void update(const Culler& culler);

  /// Casts width x height primary rays (packets of 8) and fills `image` (resized as needed).
  /// Returns false for an invalid view, or one with a pixel ray outside the oracle's range
  /// (oracle_range.hpp), which Embree could not trace.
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
