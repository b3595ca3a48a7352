// Seeded random cameras of the validation sweeps: point, path and eye-height walk views with a
// realistic near plane, eyes kept out of closed meshes.
#include <cullkit/oracle/visibility_oracle.hpp>
#include <cullkit/raster/camera.hpp>

#include "splitmix64.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace cullkit {
namespace {

// A unit direction drawn uniformly (rejection in the unit ball, away from the centre).
glm::vec3 random_direction(detail::SplitMix64& rng) noexcept {
  for (;;) {
    const glm::vec3 d(rng.uniform() * 2 - 1, rng.uniform() * 2 - 1, rng.uniform() * 2 - 1);
    const float l = glm::length(d);
    if (l > 0.05f && l <= 1.0f) return d / l;
  }
}

glm::vec3 up_for(const glm::vec3& dir) noexcept {
  return std::fabs(dir.y) > 0.95f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
}

// A closed mesh instance: its world box and where to find its triangles.
struct ClosedSolid {
  Aabb box;
  NodeId node;
  std::int32_t mesh;
};

// What the generator knows about the scene (empty lists for a bare box).
struct ViewWorld {
  Aabb bounds;
  const Scene* scene{nullptr};
  std::vector<Aabb> boxes;          // every object's world box (walk floors)
  std::vector<ClosedSolid> closed;  // closed mesh instances (eye rejection)
  float small_object{std::numeric_limits<float>::infinity()};
};

using dvec3 = glm::dvec3;

// Squared distance from p to triangle abc (Ericson, Real-Time Collision Detection 5.1.5), double.
double distance2_to_triangle(const dvec3& p, const dvec3& a, const dvec3& b, const dvec3& c) {
  const dvec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  auto d2of = [&](const dvec3& q) { return glm::dot(p - q, p - q); };
  if (d1 <= 0 && d2 <= 0) return d2of(a);
  const dvec3 bp = p - b;
  const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return d2of(b);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return d2of(a + ab * (d1 / (d1 - d3)));
  const dvec3 cp = p - c;
  const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return d2of(c);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return d2of(a + ac * (d2 / (d2 - d6)));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return d2of(b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))));
  const double denom = 1.0 / (va + vb + vc);
  return d2of(a + ab * (vb * denom) + ac * (vc * denom));
}

// True when the ray o + t d (t > 0) crosses triangle abc (Moller-Trumbore, double).
bool ray_crosses(const dvec3& o, const dvec3& d, const dvec3& a, const dvec3& b, const dvec3& c) {
  const dvec3 e1 = b - a, e2 = c - a, pv = glm::cross(d, e2);
  const double det = glm::dot(e1, pv);
  if (std::fabs(det) < 1e-300) return false;
  const double inv = 1.0 / det;
  const dvec3 tv = o - a;
  const double u = glm::dot(tv, pv) * inv;
  if (u < 0 || u > 1) return false;
  const dvec3 qv = glm::cross(tv, e1);
  const double v = glm::dot(d, qv) * inv;
  if (v < 0 || u + v > 1) return false;
  return glm::dot(e2, qv) * inv > 0;
}

// True when `eye` is inside the closed solid or nearer than `radius` to its surface. Parity of
// crossings along three fixed generic directions, majority vote: a ray through an edge or vertex
// miscounts at most one of them (the eye is at least `radius` from every triangle by then).
bool eye_in_solid(const Scene& scene, const ClosedSolid& s, const glm::vec3& eye, float radius) {
  static const std::array<dvec3, 3> dirs = {glm::normalize(dvec3(0.5773, 0.6129, 0.5397)),
                                            glm::normalize(dvec3(-0.7071, 0.3183, 0.6314)),
                                            glm::normalize(dvec3(0.2719, -0.8411, 0.4675))};
  const glm::dmat4 world(scene.graph.world(s.node));
  const dvec3 p(eye);
  const double r2 = static_cast<double>(radius) * static_cast<double>(radius);
  std::array<int, 3> crossings{};
  for (const Primitive& prim : scene.meshes[static_cast<std::size_t>(s.mesh)].primitives) {
    for (std::size_t t = 0; t + 2 < prim.indices.size(); t += 3) {
      dvec3 v[3];
      for (int k = 0; k < 3; ++k) {
        const glm::vec3& q = prim.positions[prim.indices[t + static_cast<std::size_t>(k)]];
        v[k] = dvec3(world * glm::dvec4(dvec3(q), 1.0));
      }
      if (distance2_to_triangle(p, v[0], v[1], v[2]) < r2) return true;
      for (std::size_t k = 0; k < dirs.size(); ++k) crossings[k] += ray_crosses(p, dirs[k], v[0], v[1], v[2]);
    }
  }
  return (crossings[0] % 2) + (crossings[1] % 2) + (crossings[2] % 2) >= 2;
}

bool eye_rejected(const ViewWorld& w, const glm::vec3& eye, float radius) {
  for (const ClosedSolid& s : w.closed) {
    if (eye.x < s.box.min.x - radius || eye.y < s.box.min.y - radius || eye.z < s.box.min.z - radius ||
        eye.x > s.box.max.x + radius || eye.y > s.box.max.y + radius || eye.z > s.box.max.z + radius) {
      continue;
    }
    if (eye_in_solid(*w.scene, s, eye, radius)) return true;
  }
  return false;
}

// Highest object-box top under (x, z) that lies at most `height` above the scene's bottom.
float floor_below(const ViewWorld& w, float x, float z, float height) {
  float floor = w.bounds.min.y;
  const float limit = w.bounds.min.y + height;
  for (const Aabb& b : w.boxes) {
    if (x < b.min.x || x > b.max.x || z < b.min.z || z > b.max.z) continue;
    if (b.max.y <= limit) floor = std::max(floor, b.max.y);
  }
  return floor;
}

std::vector<RandomView> generate(ViewWorld& w, const RandomViewParams& p) {
  if (w.bounds.empty()) w.bounds = Aabb{glm::vec3(-1.0f), glm::vec3(1.0f)};
  const Aabb& bounds = w.bounds;
  const float diag = std::max(glm::length(bounds.size()), 1e-3f);
  const float aspect = static_cast<float>(p.width) / static_cast<float>(p.height);
  const float n = random_view_near(bounds, w.small_object);
  // Eye to the near rectangle's corners: the camera's collision radius.
  const float t = std::tan(0.5f * p.fovy);
  const float radius = n * std::sqrt(1.0f + t * t * (1.0f + aspect * aspect));
  const float height = bounds.size().y;
  const float eye_h = height > 0.0f ? std::min(p.eye_height, 0.75f * height) : p.eye_height;
  detail::SplitMix64 rng{p.seed * 0x2545f4914f6cdd1dull + 12345u};
  std::vector<RandomView> views;
  views.reserve(p.count);
  auto point = [&]() {
    return bounds.min + glm::vec3(rng.uniform(), rng.uniform(), rng.uniform()) * bounds.size();
  };
  for (std::size_t i = 0; i < p.count; ++i) {
    RandomView r;
    r.kind = static_cast<RandomViewKind>(i % 3);
    r.near_plane = n;
    r.far_plane = i % 4 == 3 ? std::numeric_limits<float>::infinity() : 4.0f * diag;
    glm::vec3 eye(0.0f), dir(0.0f, 0.0f, -1.0f);
    for (std::uint32_t attempt = 0;; ++attempt) {
      if (r.kind == RandomViewKind::point) {
        eye = point();
        dir = random_direction(rng);
      } else if (r.kind == RandomViewKind::path) {
        const glm::vec3 a = point(), b = point();
        const float s = rng.uniform();
        eye = a + (b - a) * s;
        dir = glm::length(b - a) > 1e-6f * diag ? glm::normalize(b - a) : random_direction(rng);
      } else {
        const float x = bounds.min.x + rng.uniform() * bounds.size().x;
        const float z = bounds.min.z + rng.uniform() * bounds.size().z;
        const float yaw = 6.2831853f * rng.uniform();
        const float pitch = 0.2f * rng.uniform() - 0.1f;
        r.floor = floor_below(w, x, z, eye_h);
        eye = glm::vec3(x, r.floor + eye_h, z);
        dir = glm::vec3(std::cos(yaw) * std::cos(pitch), std::sin(pitch), std::sin(yaw) * std::cos(pitch));
      }
      if (!eye_rejected(w, eye, radius)) break;
      if (attempt == p.max_redraws) {
        r.eye_in_closed_mesh = true;
        break;
      }
      ++r.redraws;
    }
    const DepthConvention depth = i % 2 == 1 ? DepthConvention::reversed : DepthConvention::standard;
    const glm::mat4 v = look_at_matrix(eye, eye + dir, up_for(dir));
    const glm::mat4 proj = perspective_matrix(p.fovy, aspect, n, r.far_plane, depth);
    r.view = make_view(v, proj, p.width, p.height, depth);
    r.view.eye = eye;
    r.direction = dir;
    views.push_back(r);
  }
  return views;
}

std::vector<View> views_of(const std::vector<RandomView>& records) {
  std::vector<View> out;
  out.reserve(records.size());
  for (const RandomView& r : records) out.push_back(r.view);
  return out;
}

}  // namespace

float random_view_near(const Aabb& bounds, float small_object) noexcept {
  const float diag = bounds.empty() ? 1e-3f : std::max(glm::length(bounds.size()), 1e-3f);
  const float lo = 1e-5f * diag;
  const float hi = std::max(lo, std::min(1e-2f * diag, small_object));
  return std::clamp(0.2f, lo, hi);
}

std::vector<RandomView> random_view_records(const Scene& scene, const RandomViewParams& params) {
  ViewWorld w;
  w.scene = &scene;
  w.bounds = compute_stats(scene).bounds;
  std::vector<float> sizes;
  for (const NodeId node : scene.mesh_instances()) {
    const Aabb& box = scene.graph.own_bounds(node).aabb;
    if (box.empty()) continue;
    w.boxes.push_back(box);
    const glm::vec3 e = box.size();
    sizes.push_back(std::max({e.x, e.y, e.z}));
    const std::int32_t m = scene.graph.mesh(node);
    if (m >= 0 && scene.meshes[static_cast<std::size_t>(m)].closed()) w.closed.push_back({box, node, m});
  }
  if (!sizes.empty()) {
    const auto k = sizes.begin() + static_cast<std::ptrdiff_t>(sizes.size() / 2);
    std::nth_element(sizes.begin(), k, sizes.end());
    w.small_object = *k;
  }
  return generate(w, params);
}

std::vector<View> random_views(const Scene& scene, const RandomViewParams& params) {
  return views_of(random_view_records(scene, params));
}

std::vector<View> random_views(const Aabb& bounds, const RandomViewParams& params) {
  ViewWorld w;
  w.bounds = bounds;
  return views_of(generate(w, params));
}

}  // namespace cullkit
