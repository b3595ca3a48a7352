// Ray mix and agreement rule of the Embree comparisons (see ray_check.hpp).
#include <cullkit/oracle/ray_check.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cullkit {

namespace {

// SplitMix64: small, seedable, identical on every platform (no std::distribution).
struct Rng {
  std::uint64_t state;
  std::uint64_t next() noexcept {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  float uniform() noexcept { return static_cast<float>(next() >> 40) * (1.0f / 16777216.0f); }
  std::size_t below(std::size_t n) noexcept { return n == 0 ? 0 : static_cast<std::size_t>(next() % n); }
  glm::vec3 direction() noexcept {
    for (;;) {
      const glm::vec3 d(2.0f * uniform() - 1.0f, 2.0f * uniform() - 1.0f, 2.0f * uniform() - 1.0f);
      const float l = glm::dot(d, d);
      if (l > 1e-4f && l <= 1.0f) return d;
    }
  }
};

}  // namespace

std::vector<Ray> make_ray_mix(std::span<const glm::vec3> positions, std::span<const std::uint32_t> indices,
                              std::size_t count, std::uint64_t seed) {
  Rng rng{seed * 0x2545f4914f6cdd1dull + 1};
  Aabb box;
  for (std::uint32_t i : indices) {
    if (i < positions.size()) box.expand(positions[i]);
  }
  const std::size_t triangles = indices.size() / 3;
  if (box.empty() || triangles == 0) box = Aabb{glm::vec3(-1.0f), glm::vec3(1.0f)};
  glm::vec3 size = box.max - box.min;
  const float diag = glm::length(size);
  size = glm::max(size, glm::vec3(diag * 1e-3f + 1e-6f));
  auto random_in_box = [&] {
    return box.min + glm::vec3(rng.uniform(), rng.uniform(), rng.uniform()) * size;
  };
  auto vertex = [&](std::size_t t, int k) { return positions[indices[3 * t + static_cast<std::size_t>(k)]]; };
  std::vector<Ray> rays(count);
  for (std::size_t i = 0; i < count; ++i) {
    Ray& r = rays[i];
    switch (i % 4) {
      case 0:  // inside, any direction
        r.origin = random_in_box();
        r.direction = rng.direction();
        break;
      case 1: {  // outside, aimed into the box
        const glm::vec3 d = rng.direction();
        r.origin = box.center() + glm::normalize(d) * (diag * (0.75f + rng.uniform()) + 1e-3f);
        r.direction = random_in_box() - r.origin;
        break;
      }
      case 2: {  // grazing: through an edge point or a vertex of a random triangle
        glm::vec3 target = box.center();
        if (triangles > 0) {
          const std::size_t t = rng.below(triangles);
          const int k = static_cast<int>(rng.below(3));
          const float s = (rng.next() & 3u) == 0 ? 0.0f : rng.uniform();
          target = vertex(t, k) + s * (vertex(t, (k + 1) % 3) - vertex(t, k));
        }
        r.origin = target + glm::normalize(rng.direction()) * (diag * (0.05f + rng.uniform()) + 1e-3f);
        r.direction = target - r.origin;
        break;
      }
      default: {  // axis-parallel through a triangle point, along the axis closest to its normal
        glm::vec3 target = box.center();
        int axis = static_cast<int>(rng.below(3));
        if (triangles > 0) {
          const std::size_t t = rng.below(triangles);
          float u = rng.uniform();
          float v = rng.uniform();
          if (u + v > 1.0f) {
            u = 1.0f - u;
            v = 1.0f - v;
          }
          const glm::vec3 a = vertex(t, 0);
          target = a + u * (vertex(t, 1) - a) + v * (vertex(t, 2) - a);
          // A ray lying in the triangle's plane is ill-posed (it grazes the whole face).
          const glm::vec3 n = glm::abs(glm::cross(vertex(t, 1) - a, vertex(t, 2) - a));
          axis = n.x >= n.y && n.x >= n.z ? 0 : (n.y >= n.z ? 1 : 2);
        }
        const float sign = (rng.next() & 1u) ? 1.0f : -1.0f;
        r.origin = target;
        r.origin[axis] -= sign * (size[axis] * (0.1f + rng.uniform()) + 1e-3f);
        r.direction = glm::vec3(0.0f);
        r.direction[axis] = sign;
        break;
      }
    }
    if (!(glm::dot(r.direction, r.direction) > 0.0f)) r.direction = glm::vec3(0.0f, 0.0f, 1.0f);
    r.tmin = 0.0f;
    r.tmax = std::numeric_limits<float>::infinity();
  }
  return rays;
}

HitAgreement compare_hits(const Ray& ray, const OracleHit& oracle, std::uint32_t triangle, float t, float u,
                          float v, float relative_tolerance, float edge_tolerance) noexcept {
  const bool ours = triangle != OracleHit::none;
  if (oracle.hit() && ours) {
    const float scale = std::max(std::abs(oracle.t), std::abs(t));
    const glm::vec3 o = glm::abs(ray.origin);
    const float magnitude = std::max({o.x, o.y, o.z, 1e-30f});
    const float absolute =
        16.0f * std::numeric_limits<float>::epsilon() * magnitude / glm::length(ray.direction);
    if (std::abs(oracle.t - t) <= relative_tolerance * scale + absolute + 1e-7f) return HitAgreement::same;
  } else if (oracle.hit() == ours) {
    return HitAgreement::same;
  }
  auto on_edge = [edge_tolerance](float a, float b) {
    return std::min({a, b, 1.0f - a - b}) <= edge_tolerance;
  };
  // The nearer of the two reported hits is the one the other side skipped.
  const bool ours_nearer = ours && (!oracle.hit() || t < oracle.t);
  if (ours_nearer ? on_edge(u, v) : on_edge(oracle.u, oracle.v)) return HitAgreement::edge_tie;
  return HitAgreement::mismatch;
}

}  // namespace cullkit
