// Ray mix and agreement rule of the Embree comparisons (see ray_check.hpp).
#include <cullkit/oracle/ray_check.hpp>

#include "splitmix64.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace cullkit {

namespace {

// A direction drawn uniformly in the unit ball (not normalised), away from the centre.
glm::vec3 random_direction(detail::SplitMix64& rng) noexcept {
  for (;;) {
    const glm::vec3 d(2.0f * rng.uniform() - 1.0f, 2.0f * rng.uniform() - 1.0f, 2.0f * rng.uniform() - 1.0f);
    const float l = glm::dot(d, d);
    if (l > 1e-4f && l <= 1.0f) return d;
  }
}

}  // namespace

std::vector<Ray> make_ray_mix(std::span<const glm::vec3> positions, std::span<const std::uint32_t> indices,
                              std::size_t count, std::uint64_t seed) {
  detail::SplitMix64 rng{seed * 0x2545f4914f6cdd1dull + 1};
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
        r.direction = random_direction(rng);
        break;
      case 1: {  // outside, aimed into the box
        const glm::vec3 d = random_direction(rng);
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
        r.origin = target + glm::normalize(random_direction(rng)) * (diag * (0.05f + rng.uniform()) + 1e-3f);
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

double boundary_uncertainty(const Ray& ray, const glm::vec3& a, const glm::vec3& b,
                            const glm::vec3& c) noexcept {
  float magnitude = 0.0f;
  for (const glm::vec3& p : {ray.origin, a, b, c}) {
    magnitude = std::max({magnitude, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
  }
  return 32.0 * static_cast<double>(std::numeric_limits<float>::epsilon()) * static_cast<double>(magnitude);
}

RayTriangleClearance ray_triangle_clearance(const Ray& ray, const glm::vec3& a, const glm::vec3& b,
                                            const glm::vec3& c) noexcept {
  const glm::dvec3 o(ray.origin);
  const double length = glm::length(glm::dvec3(ray.direction));
  RayTriangleClearance out{0.0, true};
  if (!(length > 0.0) || !std::isfinite(length)) return out;
  const glm::dvec3 d = glm::dvec3(ray.direction) / length;
  // Vertices relative to the origin: differences of floats, exact in double at these scales.
  const std::array<glm::dvec3, 3> p = {glm::dvec3(a) - o, glm::dvec3(b) - o, glm::dvec3(c) - o};
  const double u = boundary_uncertainty(ray, a, b, c);
  std::array<double, 3> w{};
  std::array<double, 3> projected_edge{};
  for (int k = 0; k < 3; ++k) {
    const glm::dvec3& p1 = p[static_cast<std::size_t>((k + 1) % 3)];
    const glm::dvec3& p2 = p[static_cast<std::size_t>((k + 2) % 3)];
    // Twice the projected area of (ray, edge) = |projected edge| * distance of the ray to it.
    w[static_cast<std::size_t>(k)] = glm::dot(d, glm::cross(p1, p2));
    projected_edge[static_cast<std::size_t>(k)] = glm::length(glm::cross(d, p2 - p1));
  }
  const double orientation = w[0] + w[1] + w[2];
  if (orientation == 0.0) return out;
  const double sign = orientation > 0.0 ? 1.0 : -1.0;
  out.edge_on = false;
  out.signed_distance = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < 3; ++k) {
    if (projected_edge[k] <= u) {
      out.edge_on = true;
      continue;
    }
    const double distance = sign * w[k] / projected_edge[k];
    out.signed_distance = std::min(out.signed_distance, distance);
  }
  return out;
}

HitAgreement compare_hits(const Ray& ray, const OracleHit& oracle, std::uint32_t triangle, float t,
                          std::span<const glm::vec3> positions, std::span<const std::uint32_t> indices,
                          float relative_tolerance) noexcept {
  const bool ours = triangle != OracleHit::none;
  const std::size_t triangles = indices.size() / 3;
  auto corner = [&](std::uint32_t id, int k) -> glm::vec3 {
    const std::uint32_t i = indices[3 * static_cast<std::size_t>(id) + static_cast<std::size_t>(k)];
    return i < positions.size() ? positions[i] : glm::vec3(std::numeric_limits<float>::quiet_NaN());
  };
  auto valid = [&](std::uint32_t id) { return id < triangles; };
  if (oracle.hit() && ours) {
    const float scale = std::max(std::abs(oracle.t), std::abs(t));
    const glm::vec3 o = glm::abs(ray.origin);
    const float magnitude = std::max({o.x, o.y, o.z, 1e-30f});
    const float absolute =
        16.0f * std::numeric_limits<float>::epsilon() * magnitude / glm::length(ray.direction);
    if (std::abs(oracle.t - t) <= relative_tolerance * scale + absolute + 1e-7f) return HitAgreement::same;
    if (oracle.triangle == triangle && valid(triangle)) {
      // One plane, two crossing estimates: a grazing ray's crossing moves by u / |cos| along it.
      const glm::vec3 a = corner(triangle, 0), b = corner(triangle, 1), c = corner(triangle, 2);
      const glm::dvec3 n = glm::cross(glm::dvec3(b) - glm::dvec3(a), glm::dvec3(c) - glm::dvec3(a));
      const double along = std::abs(glm::dot(n, glm::dvec3(ray.direction)));
      const double spread = std::abs(static_cast<double>(oracle.t) - static_cast<double>(t)) * along;
      if (spread <= boundary_uncertainty(ray, a, b, c) * glm::length(n)) return HitAgreement::same;
    }
  } else if (oracle.hit() == ours) {
    return HitAgreement::same;
  }
  // The nearer of the two reported hits is the one the other side skipped.
  const bool ours_nearer = ours && (!oracle.hit() || t < oracle.t);
  const std::uint32_t skipped = ours_nearer ? triangle : oracle.triangle;
  const std::uint32_t other = ours_nearer ? oracle.triangle : triangle;
  const bool other_hit = ours_nearer ? oracle.hit() : ours;
  if (!valid(skipped) || (other_hit && !valid(other))) return HitAgreement::mismatch;
  auto clearance = [&](std::uint32_t id, double& u) {
    const glm::vec3 a = corner(id, 0), b = corner(id, 1), c = corner(id, 2);
    u = boundary_uncertainty(ray, a, b, c);
    return ray_triangle_clearance(ray, a, b, c);
  };
  double u = 0.0;
  const RayTriangleClearance near = clearance(skipped, u);
  if (!near.edge_on && !(std::abs(near.signed_distance) <= u)) return HitAgreement::mismatch;
  if (other_hit) {
    double u_other = 0.0;
    const RayTriangleClearance far = clearance(other, u_other);
    if (!far.edge_on && !(far.signed_distance >= -u_other)) return HitAgreement::mismatch;
  }
  return HitAgreement::edge_tie;
}

}  // namespace cullkit
