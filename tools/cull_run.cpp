// One culled frame for the tools.
#include "cull_run.hpp"

#include <cullkit/culling/view.hpp>

#include <utility>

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

VizFrame CullRun::viz_frame(const Scene& scene, const Camera& camera, const Aabb& bounds,
                            std::string title) const {
  VizFrame f;
  f.scene = &scene;
  f.culler = &culler;
  f.objects = objects;
  f.clusters = clusters;
  f.stats = &stats;
  f.occlusion_depth = context.occlusion_depth();
  f.occlusion_width = culler.config().occlusion.width;
  f.occlusion_height = culler.config().occlusion.height;
  f.occluder_objects = context.occluder_objects();
  f.occluder_clusters = context.occluder_clusters();
  f.camera = camera;
  f.bounds = bounds;
  f.title = std::move(title);
  return f;
}

}  // namespace cullkit::cli
