// Embree per-pixel visibility oracle (the seeded random views are in random_views.cpp).
#include <cullkit/oracle/oracle_range.hpp>
#include <cullkit/oracle/visibility_oracle.hpp>
#include <cullkit/raster/camera.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cullkit {

double VisibilityComparison::tightness() const noexcept {
  const std::uint64_t invisible = objects - oracle_visible;
  if (invisible == 0) return 1.0;
  const std::uint64_t culled = objects - kept;
  return static_cast<double>(culled) / static_cast<double>(invisible);
}

VisibilityOracle::VisibilityOracle(const Scene& scene, const Culler& culler)
    : scene_(&scene), culler_(&culler), embree_(EmbreeScene::from_scene(scene)) {}

void VisibilityOracle::update(const Culler& culler) {
  embree_.update(*scene_);
  culler_ = &culler;
}

bool VisibilityOracle::render(const View& view, VisibilityImage& image) const {
  if (!is_valid(view)) return false;
  const glm::mat4 inv = glm::inverse(view.view_projection);
  const bool standard = view.depth == DepthConvention::standard;
  const float z_near = standard ? -1.0f : 1.0f;
  const float z_mid = standard ? 0.0f : 0.5f;
  const float z_far = standard ? 1.0f : 0.0f;
  const int w = view.width, h = view.height;
  image.width = w;
  image.height = h;
  const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  image.object.assign(pixels, VisibilityImage::none);
  image.cluster.assign(pixels, VisibilityImage::none);
  image.depth.assign(pixels, std::numeric_limits<float>::infinity());
  std::vector<Ray> rays(static_cast<std::size_t>(w));
  std::vector<OracleHit> hits(static_cast<std::size_t>(w));
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      const float x = (static_cast<float>(i) + 0.5f) / static_cast<float>(w) * 2.0f - 1.0f;
      const float y = 1.0f - (static_cast<float>(j) + 0.5f) / static_cast<float>(h) * 2.0f;
      const glm::vec4 pn = inv * glm::vec4(x, y, z_near, 1.0f);
      const glm::vec4 pm = inv * glm::vec4(x, y, z_mid, 1.0f);
      const glm::vec4 pf = inv * glm::vec4(x, y, z_far, 1.0f);
      Ray& r = rays[static_cast<std::size_t>(i)];
      r.origin = glm::vec3(pn) / pn.w;
      const glm::vec3 mid = glm::vec3(pm) / pm.w;
      r.direction = glm::normalize(mid - r.origin);
      r.tmin = 0.0f;
      r.tmax = std::numeric_limits<float>::infinity();
      if (std::fabs(pf.w) > 1e-30f) {
        const glm::vec3 far = glm::vec3(pf) / pf.w;
        const float t = glm::dot(far - r.origin, r.direction);
        if (std::isfinite(t) && t > 0.0f) r.tmax = t;
      }
    }
    // A pixel ray outside the oracle's range would silently miss: refuse the view instead.
    for (const Ray& r : rays) {
      if (!oracle_ray_in_range(r)) return false;
    }
    embree_.intersect8(rays, hits);
    for (int i = 0; i < w; ++i) {
      const OracleHit& hit = hits[static_cast<std::size_t>(i)];
      if (!hit.hit()) continue;
      const std::size_t px =
          static_cast<std::size_t>(j) * static_cast<std::size_t>(w) + static_cast<std::size_t>(i);
      const TriangleRef ref = embree_.triangle_ref(hit.triangle);
      const std::uint32_t obj = culler_->object_of_node(ref.node);
      image.object[px] = obj;
      image.depth[px] = hit.t;
      if (obj != VisibilityImage::none) {
        image.cluster[px] = culler_->cluster_of_triangle(obj, ref.primitive, ref.local_triangle);
      }
    }
  }
  return true;
}

void VisibilityOracle::visible_sets(const VisibilityImage& image, std::span<std::uint8_t> objects,
                                    std::span<std::uint8_t> clusters) const {
  std::fill(objects.begin(), objects.end(), 0);
  std::fill(clusters.begin(), clusters.end(), 0);
  for (std::size_t p = 0; p < image.object.size(); ++p) {
    if (image.object[p] != VisibilityImage::none && image.object[p] < objects.size())
      objects[image.object[p]] = 1;
    if (image.cluster[p] != VisibilityImage::none && image.cluster[p] < clusters.size())
      clusters[image.cluster[p]] = 1;
  }
}

VisibilityComparison VisibilityOracle::compare(const VisibilityImage& image,
                                               const CullOutputs& outputs) const {
  VisibilityComparison cmp;
  const std::size_t n = culler_->object_count(), k = culler_->cluster_count();
  std::vector<std::uint8_t> obj(n), clu(k);
  visible_sets(image, obj, clu);
  cmp.objects = n;
  for (std::size_t o = 0; o < n && o < outputs.objects.size(); ++o) {
    const bool kept = outputs.objects[o] == CullReason::visible;
    cmp.oracle_visible += obj[o];
    cmp.kept += kept;
    if (obj[o] && !kept) {
      ++cmp.false_culls;
      ++cmp.false_culls_by_reason[static_cast<std::size_t>(outputs.objects[o]) % 5];
    }
  }
  if (outputs.clusters.size() >= k) {
    for (std::size_t c = 0; c < k; ++c) {
      cmp.clusters_oracle_visible += clu[c];
      if (clu[c] && outputs.clusters[c] != CullReason::visible) ++cmp.cluster_false_culls;
    }
  }
  return cmp;
}

}  // namespace cullkit
