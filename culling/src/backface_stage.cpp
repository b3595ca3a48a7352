// The cluster backface stage: meshoptimizer normal cones, perspective and orthographic forms.
#include "culler_impl.hpp"
#include "normal_cone.hpp"

namespace cullkit::detail {

void run_backface_stage(const CullerImpl& c, ContextImpl&, StageFrame& f) {
  const CullUnits& u = c.units;
  ViewScratch& vs = *f.scratch;
  StageCounters& sc = f.stats->backface;
  sc.objects_tested = vs.survivors.size();
  const glm::vec4 near = f.frustum.planes[frustum_near_plane];
  // Orthographic views: every view ray runs along the near plane's inward normal.
  const glm::vec3 view_dir(near);
  PlaneSet near_only;
  (void)near_only.add(near);
  const std::size_t removed = compact_survivors(vs, [&](std::uint32_t o, bool) {
    const std::uint32_t k0 = u.cluster_begin[o], k1 = u.cluster_begin[o + 1];
    if (k0 == k1) return true;
    // A closed mesh hides its back faces only from outside: the object must lie entirely in front
    // of the near plane (so neither the eye nor the near-plane cut is inside it).
    if (classify(near_only, u.aabb[o]) != Containment::inside) return true;
    std::size_t alive = 0;
    for (std::uint32_t k = k0; k < k1; ++k) {
      if (vs.cluster_reason[k] != CullReason::visible) continue;
      ++sc.clusters_tested;
      sc.triangles_tested += u.clusters[k].triangle_count;
      const ClusterInfo& ci = u.clusters[k];
      const bool away = ci.backface_safe && (f.perspective ? cone_faces_away(ci, f.view->eye)
                                                           : cone_faces_away_ortho(ci, view_dir));
      if (away) {
        vs.cluster_reason[k] = CullReason::backface;
        ++sc.clusters_culled;
        sc.triangles_culled += u.clusters[k].triangle_count;
      } else {
        ++alive;
      }
    }
    if (alive == 0) {
      f.objects[o] = CullReason::backface;
      return false;
    }
    return true;
  });
  sc.objects_culled += removed;
}

}  // namespace cullkit::detail
