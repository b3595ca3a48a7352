// The cluster backface stage: meshoptimizer normal cones, perspective and orthographic forms.
#include "culler_impl.hpp"

namespace cullkit::detail {
namespace {

// Normal-cone test (meshoptimizer): every triangle of the cluster faces away from `eye` when
// dot(normalize(apex - eye), axis) >= cutoff. A margin absorbs rounding.
bool cluster_backfacing(const ClusterInfo& k, const glm::vec3& eye) noexcept {
  if (!k.backface_safe || !(k.cone_cutoff < 0.999f)) return false;
  const glm::vec3 d = k.cone_apex - eye;
  const float len = glm::length(d);
  if (!(len > 0.0f)) return false;
  return glm::dot(d, k.cone_axis) >= (k.cone_cutoff + 1e-3f) * len;
}

// Orthographic form (meshoptimizer): with parallel view rays along unit `dir`, every triangle
// faces away when dot(dir, axis) >= cutoff (same margin).
bool cluster_backfacing_ortho(const ClusterInfo& k, const glm::vec3& dir) noexcept {
  if (!k.backface_safe || !(k.cone_cutoff < 0.999f)) return false;
  return glm::dot(dir, k.cone_axis) >= k.cone_cutoff + 1e-3f;
}

}  // namespace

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
      const bool away = f.perspective ? cluster_backfacing(u.clusters[k], f.view->eye)
                                      : cluster_backfacing_ortho(u.clusters[k], view_dir);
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
