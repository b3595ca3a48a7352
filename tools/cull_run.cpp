// One culled frame for the tools.
#include "cull_run.hpp"

#include <cullkit/culling/view.hpp>

namespace cullkit::cli {

CullRun::CullRun(const Scene& scene, const CullerConfig& config)
    : culler(Culler::build(scene, config)),
      context(culler.make_context()),
      objects(culler.object_count(), CullReason::visible),
      clusters(culler.cluster_count(), CullReason::visible) {}

CullStatus CullRun::cull(const Camera& camera, int width, int height) {
  const View view = make_view(camera.view(), camera.projection(), width, height, camera.depth_convention());
  stats = CullStats{};
  return culler.cull(view, context, CullOutputs{objects, clusters}, &stats);
}

}  // namespace cullkit::cli
