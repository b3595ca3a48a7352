// Padded images of boxes under affine maps (parallelepiped.hpp).
#include <cullkit/scene/parallelepiped.hpp>

#include <algorithm>
#include <cmath>

namespace cullkit {
namespace {

// Relative pad: 2^-18 (64 float ulps) of the magnitudes involved. A float affine transform rounds
// each coordinate by at most ~3 ulps of sum_j |A_ij p_j| + |t_i| (<= 9 map_norm |p| + 3 |world|),
// the float box misses its points by an ulp of its own magnitude, and the double arithmetic here
// adds nothing of that order: 64 ulps of (world magnitude + local magnitude * map_norm) hold all
// of them with room to spare.
constexpr double relative_pad = 1.0 / 262144.0;
// Faces meeting at an angle whose sine is below this are too sheared to pad reliably.
constexpr double min_face_sine = 1e-2;
// sqrt(3): a cube of half side `pad` (per-coordinate rounding) lies in the ball of radius
// sqrt(3) pad, whose support along any face normal is that radius.
constexpr double sqrt3 = 1.7320508075688772;

double max_abs(const glm::dvec3& v) noexcept {
  return std::max({std::fabs(v.x), std::fabs(v.y), std::fabs(v.z)});
}

}  // namespace

std::optional<Parallelepiped> padded_image(const Obb& local, const glm::mat4& world) noexcept {
  if (local.empty()) return std::nullopt;
  const glm::dmat3 a(world);
  Parallelepiped out;
  out.centre = a * glm::dvec3(local.center) + glm::dvec3(world[3]);
  glm::dvec3 dir[3];
  double magnitude = max_abs(out.centre), map_norm = 0.0;
  for (int k = 0; k < 3; ++k) {
    // The mapped axis keeps its direction when the half extent is 0 (a flat cluster).
    dir[k] = a * glm::dvec3(local.axes[k]);
    out.half_edges[k] = dir[k] * static_cast<double>(local.half_extents[k]);
    magnitude +=
        std::fabs(out.half_edges[k].x) + std::fabs(out.half_edges[k].y) + std::fabs(out.half_edges[k].z);
    map_norm = std::max(map_norm, glm::length(dir[k]));
  }
  // What a float transform of a local point rounds against: its local magnitude, mapped.
  const double local_magnitude =
      max_abs(glm::dvec3(local.center)) + static_cast<double>(local.half_extents.x) +
      static_cast<double>(local.half_extents.y) + static_cast<double>(local.half_extents.z);
  const double pad = relative_pad * (magnitude + local_magnitude * map_norm);
  if (!(pad > 0.0) || !std::isfinite(pad)) return std::nullopt;
  for (int k = 0; k < 3; ++k) {
    const glm::dvec3 n = glm::cross(dir[(k + 1) % 3], dir[(k + 2) % 3]);
    const double ln = glm::length(n), ld = glm::length(dir[k]);
    if (!(ln > 0.0) || !(ld > 0.0)) return std::nullopt;
    // Lengthening half edge k by s moves the two faces the other edges span out by s * sine,
    // sine = |n . d| / (|n| |d|); no face moves in.
    const double sine = std::fabs(glm::dot(n, dir[k])) / (ln * ld);
    if (!(sine >= min_face_sine)) return std::nullopt;
    out.half_edges[k] += dir[k] * (sqrt3 * pad / (sine * ld));
  }
  if (!std::isfinite(out.centre.x + out.centre.y + out.centre.z)) return std::nullopt;
  return out;
}

std::optional<Parallelepiped> padded_image(const Aabb& local, const glm::mat4& world) noexcept {
  if (local.empty()) return std::nullopt;
  // The float centre and half extents may miss the box by an ulp of its magnitude: the local term
  // of the pad covers it.
  Obb box;
  box.center = local.center();
  box.half_extents = 0.5f * (local.max - local.min);
  return padded_image(box, world);
}

bool contains(const Parallelepiped& box, const glm::dvec3& p) noexcept {
  const double det = glm::determinant(box.half_edges);
  if (!(std::fabs(det) > 0.0) || !std::isfinite(det)) return false;
  const glm::dvec3 t = glm::inverse(box.half_edges) * (p - box.centre);
  return std::fabs(t.x) <= 1.0 && std::fabs(t.y) <= 1.0 && std::fabs(t.z) <= 1.0;
}

}  // namespace cullkit
