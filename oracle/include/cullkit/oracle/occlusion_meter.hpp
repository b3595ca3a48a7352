#pragma once
// How much of its job the occlusion stage does, measured against the Embree oracle. For one
// view, at object level and at cluster level:
//   frustum survivors  S = units the frustum stage keeps,
//   hidden survivors   H = units of S the oracle does not see,
//   occlusion culled   C = units whose CullReason is occlusion,
//   occlusion share      = C / H (undefined when H = 0).
// With zero false culls every occlusion-culled unit is in H, so the share lies in [0, 1].
//
// S comes from a frustum-only twin of the measured culler (same configuration, every stage but
// the frustum stage off) culling the same view, not from the measured run's reasons: the twin's
// result is the frustum stage's output by definition, whatever a later (or fused, hierarchical)
// stage writes into the reasons of units it removes. The frustum stage is deterministic per view
// (plane masks and coherency hints change the order of tests, never a classification), so the
// twin keeps exactly what the measured culler's frustum stage keeps. The twin costs one extra
// frustum pass per view.
#include <cullkit/culling/culler.hpp>
#include <cullkit/oracle/visibility_oracle.hpp>

#include <cmath>
#include <cstdint>
#include <vector>

namespace cullkit {

/// Occlusion accounting of one level (objects or clusters), for one view or summed over views.
struct OcclusionShare {
  std::uint64_t frustum_survivors{0};  ///< Units kept by the frustum stage (all units without it).
  std::uint64_t hidden_survivors{0};   ///< Frustum survivors the oracle does not see.
  std::uint64_t occlusion_culled{0};   ///< Units culled by the occlusion stage.
  /// occlusion_culled / hidden_survivors; NaN when hidden_survivors is 0 (nothing to cull).
  [[nodiscard]] double share() const noexcept {
    return hidden_survivors == 0
               ? std::nan("")
               : static_cast<double>(occlusion_culled) / static_cast<double>(hidden_survivors);
  }
  /// Adds another view's counts (pooled share = summed culled / summed hidden).
  OcclusionShare& operator+=(const OcclusionShare& o) noexcept {
    frustum_survivors += o.frustum_survivors;
    hidden_survivors += o.hidden_survivors;
    occlusion_culled += o.occlusion_culled;
    return *this;
  }
};

/// Object-level and cluster-level accounting of one view.
struct OcclusionAccounting {
  OcclusionShare objects;   ///< Objects (clustered ones count as one unit each too).
  OcclusionShare clusters;  ///< Clusters of clustered objects (all zero when there are none).
};

/// Measures a culler's occlusion stage view by view (holds the frustum-only twin and its buffers).
class OcclusionMeter {
 public:
  /// Builds the twin from `culler.config()`; scene and culler must outlive the meter.
  OcclusionMeter(const Scene& scene, const Culler& culler);
  /// Counts S, H and C for a view the measured culler has just culled into `outputs`; `image` is
  /// the oracle's render of the same view. Returns all zeros when the twin refuses the view.
  [[nodiscard]] OcclusionAccounting measure(const View& view, const VisibilityOracle& oracle,
                                            const VisibilityImage& image, const CullOutputs& outputs);

 private:
  const Culler* culler_;
  Culler twin_;
  CullContext context_;
  std::vector<CullReason> objects_, clusters_;
  std::vector<std::uint8_t> seen_objects_, seen_clusters_;
};

}  // namespace cullkit
