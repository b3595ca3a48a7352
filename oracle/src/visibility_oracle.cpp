// Embree per-pixel visibility oracle and the seeded random views of the validation sweeps.
#include <cullkit/oracle/visibility_oracle.hpp>
#include <cullkit/raster/camera.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cullkit {
namespace {

// splitmix64: portable, seedable, no std::distribution (same numbers everywhere).
struct Rng {
  std::uint64_t s;
  std::uint64_t next() noexcept {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  float uniform() noexcept { return static_cast<float>(next() >> 40) * (1.0f / 16777216.0f); }
  glm::vec3 direction() noexcept {
    for (;;) {
      const glm::vec3 d(uniform() * 2 - 1, uniform() * 2 - 1, uniform() * 2 - 1);
      const float l = glm::length(d);
      if (l > 0.05f && l <= 1.0f) return d / l;
    }
  }
};

glm::vec3 up_for(const glm::vec3& dir) noexcept {
  return std::fabs(dir.y) > 0.95f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
}

}  // namespace

double VisibilityComparison::tightness() const noexcept {
  const std::uint64_t invisible = objects - oracle_visible;
  if (invisible == 0) return 1.0;
  const std::uint64_t culled = objects - kept;
  return static_cast<double>(culled) / static_cast<double>(invisible);
}

std::vector<View> random_views(const Aabb& bounds_in, const RandomViewParams& p) {
  Aabb bounds = bounds_in;
  if (bounds.empty()) bounds = Aabb{glm::vec3(-1.0f), glm::vec3(1.0f)};
  const float diag = std::max(glm::length(bounds.size()), 1e-3f);
  Rng rng{p.seed * 0x2545f4914f6cdd1dull + 12345u};
  std::vector<View> views;
  views.reserve(p.count);
  const float aspect = static_cast<float>(p.width) / static_cast<float>(p.height);
  for (std::size_t i = 0; i < p.count; ++i) {
    auto point = [&]() {
      return bounds.min + glm::vec3(rng.uniform(), rng.uniform(), rng.uniform()) * bounds.size();
    };
    glm::vec3 eye, dir;
    if (i % 2 == 0) {
      eye = point();
      dir = rng.direction();
    } else {
      const glm::vec3 a = point(), b = point();
      const float t = rng.uniform();
      eye = a + (b - a) * t;
      dir = glm::length(b - a) > 1e-6f * diag ? glm::normalize(b - a) : rng.direction();
    }
    const DepthConvention depth = i % 3 == 2 ? DepthConvention::reversed : DepthConvention::standard;
    const float n = std::max(1e-3f * diag, 1e-3f);
    const float f = i % 4 == 3 ? std::numeric_limits<float>::infinity() : 4.0f * diag;
    const glm::mat4 v = look_at_matrix(eye, eye + dir, up_for(dir));
    const glm::mat4 proj = perspective_matrix(p.fovy, aspect, n, f, depth);
    View view = make_view(v, proj, p.width, p.height, depth);
    view.eye = eye;
    views.push_back(view);
  }
  return views;
}

VisibilityOracle::VisibilityOracle(const Scene& scene, const Culler& culler)
    : scene_(&scene), culler_(&culler), embree_(EmbreeScene::from_scene(scene)) {}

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
