// Self-occlusion, the occlusion stage's first step: clusters hidden by their own primitive.
//
// Argument: let P be a closed, consistently oriented triangle mesh (Primitive::solid) lying wholly
// beyond the near plane, so the eye is outside the solid it bounds and no part of it is clipped.
// A view ray meeting P at a point p of a back-facing triangle leaves the solid there; since the
// ray starts outside, it entered the solid earlier, through a front-facing triangle of P at a
// nearer point q on the same ray (and in the same pixel). So p is hidden by q, whatever the
// materials' sidedness, and a cluster whose normal cone proves every triangle back-facing
// (normal_cone.hpp, with its margin) is hidden. The far and side planes cut q no later than p.
// Orthographic views run the same argument with parallel rays. Deformed (skinned, morphed) meshes
// are never solid: their rest-pose cones do not bound the animated triangles.
#include "culler_impl.hpp"
#include "normal_cone.hpp"

namespace cullkit::detail {

void cull_self_occluded(const CullerImpl& c, StageFrame& f) {
  const CullUnits& u = c.units;
  ViewScratch& vs = *f.scratch;
  StageCounters& sc = f.stats->occlusion;
  const glm::vec4 near = f.frustum.planes[frustum_near_plane];
  const glm::vec3 view_dir(near);  // orthographic rays run along the near plane's inward normal
  PlaneSet near_only;
  (void)near_only.add(near);
  sc.objects_culled += compact_survivors(vs, [&](std::uint32_t o, bool) {
    const std::uint32_t k0 = u.cluster_begin[o], k1 = u.cluster_begin[o + 1];
    if (k0 == k1 || classify(near_only, u.aabb[o]) != Containment::inside) return true;
    bool alive = false;
    for (std::uint32_t k = k0; k < k1; ++k) {
      if (vs.cluster_reason[k] != CullReason::visible) continue;
      const ClusterInfo& ci = u.clusters[k];
      const bool away = ci.solid && (f.perspective ? cone_faces_away(ci, f.view->eye)
                                                   : cone_faces_away_ortho(ci, view_dir));
      if (!away) {
        alive = true;
        continue;
      }
      vs.cluster_reason[k] = CullReason::occlusion;
      ++sc.clusters_culled;
      sc.triangles_culled += ci.triangle_count;
    }
    if (alive) return true;
    f.objects[o] = CullReason::occlusion;
    return false;
  });
}

}  // namespace cullkit::detail
