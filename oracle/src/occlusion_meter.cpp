// Occlusion share against the oracle: a frustum-only twin culler gives the frustum survivors.
#include <cullkit/oracle/occlusion_meter.hpp>

#include <algorithm>
#include <span>

namespace cullkit {
namespace {

CullerConfig frustum_only(CullerConfig config) {
  config.stages = has_stage(config.stages, CullStage::frustum) ? CullStage::frustum : CullStage::none;
  return config;
}

}  // namespace

OcclusionMeter::OcclusionMeter(const Scene& scene, const Culler& culler)
    : culler_(&culler),
      twin_(Culler::build(scene, frustum_only(culler.config()))),
      context_(twin_.make_context()),
      objects_(twin_.object_count()),
      clusters_(twin_.cluster_count()),
      seen_objects_(culler.object_count()),
      seen_clusters_(culler.cluster_count()) {}

OcclusionAccounting OcclusionMeter::measure(const View& view, const VisibilityOracle& oracle,
                                            const VisibilityImage& image, const CullOutputs& outputs) {
  OcclusionAccounting a;
  if (twin_.cull(view, context_, {objects_, clusters_}) != CullStatus::ok) return a;
  oracle.visible_sets(image, seen_objects_, seen_clusters_);
  auto count = [](OcclusionShare& s, std::span<const CullReason> frustum, std::span<const CullReason> full,
                  std::span<const std::uint8_t> seen) {
    const std::size_t n = std::min({frustum.size(), full.size(), seen.size()});
    for (std::size_t i = 0; i < n; ++i) {
      const bool survivor = frustum[i] == CullReason::visible;
      s.frustum_survivors += survivor;
      s.hidden_survivors += survivor && !seen[i];
      s.occlusion_culled += full[i] == CullReason::occlusion;
    }
  };
  count(a.objects, objects_, outputs.objects, seen_objects_);
  if (outputs.clusters.size() >= clusters_.size())
    count(a.clusters, clusters_, outputs.clusters, seen_clusters_);
  return a;
}

}  // namespace cullkit
