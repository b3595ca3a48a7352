// Tight oriented boxes of point sets (obb_from_points).
#include <cullkit/scene/obb.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace cullkit {

namespace {

// Eigenvectors of a symmetric 3x3 matrix by cyclic Jacobi rotations (columns of the result).
glm::dmat3 symmetric_eigenvectors(glm::dmat3 a) {
  glm::dmat3 v(1.0);
  for (int sweep = 0; sweep < 32; ++sweep) {
    const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    const double diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
    if (off <= 1e-30 * diag || off == 0.0) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (a[p][q] == 0.0) continue;
        const double theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0);
        const double s = t * c;
        // A <- J^T A J with J the rotation in the (p, q) plane.
        for (int k = 0; k < 3; ++k) {
          const double akp = a[k][p];
          const double akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {
          const double apk = a[p][k];
          const double aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {
          const double vkp = v[p][k];
          const double vkq = v[q][k];
          v[p][k] = c * vkp - s * vkq;
          v[q][k] = s * vkp + c * vkq;
        }
      }
  }
  return v;
}

// Orthonormal right-handed float frame from any (nearly orthonormal) double frame.
glm::mat3 orthonormalize(const glm::dmat3& f) {
  glm::dvec3 x = glm::normalize(f[0]);
  glm::dvec3 y = f[1] - x * glm::dot(x, f[1]);
  if (glm::dot(y, y) < 1e-24)
    y = std::abs(x.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0), y -= x * glm::dot(x, y);
  y = glm::normalize(y);
  const glm::dvec3 z = glm::cross(x, y);
  return glm::mat3(glm::vec3(x), glm::vec3(y), glm::vec3(z));
}

// The box with the given axes that encloses every point. The half extents are measured with the
// same expression contains() uses, so every input point passes contains() exactly. When
// `extremes` is given it receives the indices of the points with the smallest and largest
// coordinate along each axis (lo0, hi0, lo1, hi1, lo2, hi2).
Obb fit_to_axes(std::span<const glm::vec3> points, const glm::mat3& axes, std::size_t* extremes = nullptr) {
  float lo[3] = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
                 std::numeric_limits<float>::infinity()};
  float hi[3] = {-lo[0], -lo[1], -lo[2]};
  std::size_t lo_i[3] = {0, 0, 0};
  std::size_t hi_i[3] = {0, 0, 0};
  const glm::vec3 a0 = axes[0], a1 = axes[1], a2 = axes[2];
  for (std::size_t i = 0; i < points.size(); ++i) {
    const glm::vec3& p = points[i];
    const float q[3] = {glm::dot(p, a0), glm::dot(p, a1), glm::dot(p, a2)};
    for (int k = 0; k < 3; ++k) {
      if (q[k] < lo[k]) lo[k] = q[k], lo_i[k] = i;
      if (q[k] > hi[k]) hi[k] = q[k], hi_i[k] = i;
    }
  }
  if (extremes != nullptr) {
    for (int k = 0; k < 3; ++k) extremes[2 * k] = lo_i[k], extremes[2 * k + 1] = hi_i[k];
  }
  Obb box;
  box.axes = axes;
  box.center = axes * glm::vec3(0.5f * (lo[0] + hi[0]), 0.5f * (lo[1] + hi[1]), 0.5f * (lo[2] + hi[2]));
  float h[3] = {0.0f, 0.0f, 0.0f};
  const glm::vec3 c = box.center;
  for (const glm::vec3& p : points) {
    const glm::vec3 d = p - c;
    const float q[3] = {std::abs(glm::dot(d, a0)), std::abs(glm::dot(d, a1)), std::abs(glm::dot(d, a2))};
    for (int k = 0; k < 3; ++k) h[k] = q[k] > h[k] ? q[k] : h[k];
  }
  box.half_extents = glm::vec3(h[0], h[1], h[2]);
  return box;
}

glm::dvec3 pca_mean_and_axes(std::span<const glm::vec3> points, glm::dmat3& axes) {
  glm::dvec3 mean(0.0);
  for (const glm::vec3& p : points) mean += glm::dvec3(p);
  mean /= static_cast<double>(points.size());
  glm::dmat3 cov(0.0);
  for (const glm::vec3& p : points) {
    const glm::dvec3 d = glm::dvec3(p) - mean;
    cov += glm::outerProduct(d, d);
  }
  axes = symmetric_eigenvectors(cov);
  return mean;
}

// ---- Orientation search on a small working set (double precision) ----

// Objective: volume, plus tiny area and size terms so that flat and collinear sets (volume 0 in
// many orientations) still prefer the smallest rectangle or segment.
double box_cost(const glm::dvec3& h) {
  const double l = h.x + h.y + h.z;
  return h.x * h.y * h.z + 1e-4 * (h.x * h.y + h.y * h.z + h.z * h.x) * l + 1e-8 * l * l * l;
}

struct Frame {
  glm::dmat3 axes{1.0};
  double cost{std::numeric_limits<double>::infinity()};
};

double frame_cost(std::span<const glm::dvec3> s, const glm::dmat3& axes) {
  glm::dvec3 lo(std::numeric_limits<double>::infinity());
  glm::dvec3 hi(-std::numeric_limits<double>::infinity());
  for (const glm::dvec3& p : s) {
    const glm::dvec3 q(glm::dot(p, axes[0]), glm::dot(p, axes[1]), glm::dot(p, axes[2]));
    lo = glm::min(lo, q);
    hi = glm::max(hi, q);
  }
  return box_cost(0.5 * (hi - lo));
}

glm::dvec3 any_perpendicular(const glm::dvec3& u) {
  const glm::dvec3 t = std::abs(u.x) < 0.6 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  return glm::normalize(t - u * glm::dot(u, t));
}

double cross2(const glm::dvec2& o, const glm::dvec2& a, const glm::dvec2& b) {
  return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

// Scratch buffers reused by every 2D solve of one fit.
struct Scratch {
  std::vector<glm::dvec2> pts2;
  std::vector<glm::dvec2> hull;
};

// The best box with one axis fixed to u: project onto the plane perpendicular to u, take the 2D
// convex hull (Andrew's monotone chain) and the minimum-area rectangle, which has a side on a hull
// edge (Freeman and Shapira 1975).
Frame best_around_axis(std::span<const glm::dvec3> s, glm::dvec3 u, Scratch& scratch) {
  u = glm::normalize(u);
  const glm::dvec3 v = any_perpendicular(u);
  const glm::dvec3 w = glm::cross(u, v);
  auto& pts = scratch.pts2;
  pts.clear();
  double ulo = std::numeric_limits<double>::infinity();
  double uhi = -ulo;
  for (const glm::dvec3& p : s) {
    pts.emplace_back(glm::dot(p, v), glm::dot(p, w));
    const double t = glm::dot(p, u);
    ulo = std::min(ulo, t);
    uhi = std::max(uhi, t);
  }
  std::sort(pts.begin(), pts.end(),
            [](const glm::dvec2& a, const glm::dvec2& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  auto& hull = scratch.hull;
  hull.assign(2 * pts.size() + 1, glm::dvec2(0.0));
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross2(hull[k - 2], hull[k - 1], pts[i]) <= 0.0) --k;
    hull[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross2(hull[k - 2], hull[k - 1], pts[i - 1]) <= 0.0) --k;
    hull[k++] = pts[i - 1];
  }
  const std::size_t h = k > 1 ? k - 1 : k;  // The last point repeats the first.
  const double hu = 0.5 * (uhi - ulo);
  Frame best;
  auto record = [&](const glm::dvec2& e, const glm::dvec2& f, double ew, double fw) {
    const double cost = box_cost(glm::dvec3(0.5 * ew, 0.5 * fw, hu));
    if (cost < best.cost) {
      best.cost = cost;
      const glm::dvec3 x = v * e.x + w * e.y;
      const glm::dvec3 y = v * f.x + w * f.y;
      best.axes = glm::dmat3(x, y, glm::cross(x, y));
    }
  };
  if (h == 2) {
    const glm::dvec2 d = hull[1] - hull[0];
    const double len = glm::length(d);
    if (len > 0.0) record(d / len, glm::dvec2(-d.y, d.x) / len, len, 0.0);
  } else if (h >= 3) {
    // Rotating calipers over the counter-clockwise hull: for edge i the rectangle's sides are the
    // edge itself (min along the inward normal f) and the support points along +e, -e and +f,
    // which only move forward as the edge direction turns, so all edges cost O(h) together.
    std::size_t r = 0, t = 0, l = 0;
    bool started = false;
    for (std::size_t i = 0; i < h; ++i) {
      glm::dvec2 e = hull[(i + 1) % h] - hull[i];
      const double len = glm::length(e);
      if (!(len > 0.0)) continue;
      e /= len;
      const glm::dvec2 f(-e.y, e.x);
      if (!started) {
        for (std::size_t k = 0; k < h; ++k) {
          if (glm::dot(hull[k], e) > glm::dot(hull[r], e)) r = k;
          if (glm::dot(hull[k], f) > glm::dot(hull[t], f)) t = k;
          if (glm::dot(hull[k], e) < glm::dot(hull[l], e)) l = k;
        }
        started = true;
      } else {
        for (std::size_t g = 0; g < h && glm::dot(hull[(r + 1) % h], e) > glm::dot(hull[r], e); ++g)
          r = (r + 1) % h;
        for (std::size_t g = 0; g < h && glm::dot(hull[(t + 1) % h], f) > glm::dot(hull[t], f); ++g)
          t = (t + 1) % h;
        for (std::size_t g = 0; g < h && glm::dot(hull[(l + 1) % h], e) < glm::dot(hull[l], e); ++g)
          l = (l + 1) % h;
      }
      record(e, f, glm::dot(hull[r] - hull[l], e), glm::dot(hull[t] - hull[i], f));
    }
  }
  if (!(best.cost < std::numeric_limits<double>::infinity())) {
    // All points project to one spot: any rectangle orientation is optimal.
    best.axes = glm::dmat3(v, w, u);
    best.cost = box_cost(glm::dvec3(0.0, 0.0, hu));
  }
  return best;
}

// Local orientation search: tilt each axis by +-delta towards the others, re-solve the 2D
// problem around the tilted axis, keep improvements; delta shrinks geometrically.
Frame local_search(std::span<const glm::dvec3> s, Frame f, Scratch& scratch, double delta_start,
                   double delta_end) {
  for (double delta = delta_start; delta >= delta_end; delta *= 0.25) {
    const double cd = std::cos(delta);
    const double sd = std::sin(delta);
    for (int round = 0; round < 3; ++round) {
      bool improved = false;
      for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 3; ++j) {
          if (j == k) continue;
          for (double sign : {1.0, -1.0}) {
            const Frame g = best_around_axis(s, f.axes[k] * cd + f.axes[j] * (sign * sd), scratch);
            if (g.cost < f.cost * (1.0 - 1e-9)) {
              f = g;
              improved = true;
            }
          }
        }
      if (!improved) break;
    }
  }
  return f;
}

// DiTO-26 style direction set (Larsson and Kallberg 2011): the 13 face, edge and vertex
// directions of a cube; with the three PCA axes they pick the working set of large inputs.
constexpr double kDirs[13][3] = {{1, 0, 0},  {0, 1, 0},   {0, 0, 1}, {1, 1, 1},  {1, 1, -1},
                                 {1, -1, 1}, {1, -1, -1}, {1, 1, 0}, {1, -1, 0}, {1, 0, 1},
                                 {1, 0, -1}, {0, 1, 1},   {0, 1, -1}};

// How hard to search: `full` for obb_from_points, `fast` for merge (few candidate axes, no local
// search), since merging runs once per node of a refitted hierarchy.
enum class Effort { full, fast };

// Orientation search on the working set s. Every candidate axis u gets the exact best rectangle
// around it; with full effort the best two are refined by the local search.
Frame search_orientation(std::span<const glm::dvec3> s, std::span<const glm::dvec3> extra_axes, Effort effort,
                         Scratch& scratch) {
  glm::dvec3 cand[32];
  std::size_t nc = 0;
  for (const glm::dvec3& a : extra_axes)
    if (nc < 32) cand[nc++] = a;
  if (effort == Effort::full) {
    for (const auto& d : kDirs) cand[nc++] = glm::normalize(glm::dvec3(d[0], d[1], d[2]));
    // DiTO's base triangle: the farthest pair of working points and the point farthest from
    // their line; its normal and edges are typical face and edge directions of tight boxes.
    if (s.size() >= 3 && s.size() <= 512) {
      std::size_t a = 0, b = 0;
      double best = -1.0;
      for (std::size_t i = 0; i < s.size(); ++i)
        for (std::size_t j = i + 1; j < s.size(); ++j) {
          const double d2 = glm::dot(s[i] - s[j], s[i] - s[j]);
          if (d2 > best) best = d2, a = i, b = j;
        }
      const glm::dvec3 e0 = s[b] - s[a];
      std::size_t c = a;
      best = -1.0;
      for (std::size_t i = 0; i < s.size(); ++i) {
        const glm::dvec3 x = glm::cross(e0, s[i] - s[a]);
        if (glm::dot(x, x) > best) best = glm::dot(x, x), c = i;
      }
      for (const glm::dvec3& v : {glm::cross(e0, s[c] - s[a]), e0, s[c] - s[a], s[c] - s[b]})
        if (glm::dot(v, v) > 0.0 && nc < 32) cand[nc++] = glm::normalize(v);
    }
  }
  Frame first, second;
  for (std::size_t i = 0; i < nc; ++i) {
    if (!(glm::dot(cand[i], cand[i]) > 0.0)) continue;
    const Frame f = best_around_axis(s, cand[i], scratch);
    if (f.cost < first.cost) {
      second = first;
      first = f;
    } else if (f.cost < second.cost) {
      second = f;
    }
  }
  if (effort == Effort::fast) return first;
  Frame best = local_search(s, first, scratch, 0.1, 4e-3);
  // A second start only when it is competitive: it guards against a poor local optimum.
  if (second.cost < first.cost * 1.05) {
    const Frame other = local_search(s, second, scratch, 0.1, 4e-3);
    if (other.cost < best.cost) best = other;
  }
  return best;
}

// Working sets up to this size are searched directly; larger inputs are reduced to extremal
// points (DiTO) plus the points that touch the box in later rounds.
constexpr std::size_t kDirectLimit = 32;

// Indices of the extreme points along 16 fixed directions, in one vectorisable pass.
void extremes16(std::span<const glm::vec3> points, const glm::dvec3 (&dirs)[16], std::size_t (&idx)[32]) {
  float dx[16], dy[16], dz[16], lo[16], hi[16];
  std::uint32_t lo_i[16], hi_i[16];
  for (int k = 0; k < 16; ++k) {
    dx[k] = static_cast<float>(dirs[k].x), dy[k] = static_cast<float>(dirs[k].y);
    dz[k] = static_cast<float>(dirs[k].z);
    lo[k] = std::numeric_limits<float>::infinity(), hi[k] = -lo[k];
    lo_i[k] = hi_i[k] = 0;
  }
  // 32-bit indices keep the compare-and-select loop in SIMD lanes; larger inputs go in blocks.
  constexpr std::size_t kBlock = std::size_t{1} << 31;
  for (std::size_t base = 0; base < points.size(); base += kBlock) {
    const std::size_t end = std::min(points.size(), base + kBlock);
    for (std::size_t i = base; i < end; ++i) {
      const float px = points[i].x, py = points[i].y, pz = points[i].z;
      const auto li = static_cast<std::uint32_t>(i - base);
      for (int k = 0; k < 16; ++k) {
        const float t = px * dx[k] + py * dy[k] + pz * dz[k];
        const bool below = t < lo[k];
        const bool above = t > hi[k];
        lo[k] = below ? t : lo[k];
        lo_i[k] = below ? li : lo_i[k];
        hi[k] = above ? t : hi[k];
        hi_i[k] = above ? li : hi_i[k];
      }
    }
    for (int k = 0; k < 16; ++k) {
      // Only the first block's indices survive; later blocks update when strictly better.
      if (base == 0) {
        idx[2 * k] = lo_i[k];
        idx[2 * k + 1] = hi_i[k];
      } else {
        if (points[base + lo_i[k]].x * dx[k] + points[base + lo_i[k]].y * dy[k] +
                points[base + lo_i[k]].z * dz[k] <
            points[idx[2 * k]].x * dx[k] + points[idx[2 * k]].y * dy[k] + points[idx[2 * k]].z * dz[k])
          idx[2 * k] = base + lo_i[k];
        if (points[base + hi_i[k]].x * dx[k] + points[base + hi_i[k]].y * dy[k] +
                points[base + hi_i[k]].z * dz[k] >
            points[idx[2 * k + 1]].x * dx[k] + points[idx[2 * k + 1]].y * dy[k] +
                points[idx[2 * k + 1]].z * dz[k])
          idx[2 * k + 1] = base + hi_i[k];
      }
      lo[k] = std::numeric_limits<float>::infinity(), hi[k] = -lo[k];
      lo_i[k] = hi_i[k] = 0;
    }
  }
}

void dedupe(std::vector<glm::dvec3>& s) {
  std::sort(s.begin(), s.end(), [](const glm::dvec3& a, const glm::dvec3& b) {
    return a.x < b.x || (a.x == b.x && (a.y < b.y || (a.y == b.y && a.z < b.z)));
  });
  s.erase(std::unique(s.begin(), s.end()), s.end());
}

bool all_finite(std::span<const glm::vec3> points) {
  bool ok = true;
  for (const glm::vec3& p : points) ok &= std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
  return ok;
}

Obb nan_obb() {
  Obb bad;
  bad.center = glm::vec3(std::numeric_limits<float>::quiet_NaN());
  bad.half_extents = glm::vec3(std::numeric_limits<float>::quiet_NaN());
  return bad;
}

bool cheaper(const Obb& a, const Obb& b) {
  return box_cost(glm::dvec3(a.half_extents)) < box_cost(glm::dvec3(b.half_extents));
}

// The fit shared by obb_from_points and merge; `hint_axes` are extra candidate axes (the input
// boxes' axes when merging).
Obb fit_points(std::span<const glm::vec3> points, std::span<const glm::dvec3> hint_axes, Effort effort) {
  if (points.empty()) return Obb{};
  if (!all_finite(points)) return nan_obb();
  glm::dmat3 pca;
  const glm::dvec3 mean = pca_mean_and_axes(points, pca);
  Scratch scratch;
  std::vector<glm::dvec3> axes(hint_axes.begin(), hint_axes.end());
  for (int i = 0; i < 3; ++i) axes.push_back(pca[i]);
  // Work relative to the mean: keeps the double arithmetic well conditioned for far-away sets.
  std::vector<glm::dvec3> s;
  const bool direct = points.size() <= kDirectLimit;
  // Costs of the axis-aligned and PCA boxes, known from the extremal points of large inputs.
  double alt_cost[2] = {0.0, 0.0};
  if (direct) {
    for (const glm::vec3& p : points) s.push_back(glm::dvec3(p) - mean);
  } else {
    glm::dvec3 dirs[16];
    for (int k = 0; k < 13; ++k) dirs[k] = glm::normalize(glm::dvec3(kDirs[k][0], kDirs[k][1], kDirs[k][2]));
    for (int i = 0; i < 3; ++i) dirs[13 + i] = pca[i];
    std::size_t idx[32];
    extremes16(points, dirs, idx);
    for (std::size_t i : idx) s.push_back(glm::dvec3(points[i]) - mean);
    for (int alt = 0; alt < 2; ++alt) {
      glm::dvec3 h;
      for (int k = 0; k < 3; ++k) {
        const int d = alt == 0 ? k : 13 + k;
        h[k] = 0.5 * (glm::dot(glm::dvec3(points[idx[2 * d + 1]]), dirs[d]) -
                      glm::dot(glm::dvec3(points[idx[2 * d]]), dirs[d]));
      }
      alt_cost[alt] = box_cost(h);
    }
  }
  dedupe(s);
  Frame best = search_orientation(s, axes, effort, scratch);
  std::size_t ext[6];
  Obb box = fit_to_axes(points, orthonormalize(best.axes), ext);
  if (!direct) {
    // Active-set rounds: the working set may miss points that stick out of the box found for
    // it; add the points touching the true box and re-search locally while that helps.
    for (int round = 0; round < 3; ++round) {
      const std::size_t before = s.size();
      for (std::size_t i : ext) s.push_back(glm::dvec3(points[i]) - mean);
      dedupe(s);
      if (s.size() == before) break;
      best.cost = frame_cost(s, best.axes);
      if (effort == Effort::full) {
        best = local_search(s, best, scratch, 0.01, 4e-3);
      } else {
        best = search_orientation(s, axes, effort, scratch);
      }
      const Obb next = fit_to_axes(points, orthonormalize(best.axes), ext);
      if (!cheaper(next, box)) break;
      box = next;
    }
  }
  // The axis-aligned and PCA boxes are cheap to check and guard against a poor local optimum.
  const glm::mat3 alt_axes[2] = {glm::mat3(1.0f), orthonormalize(pca)};
  for (int alt = 0; alt < 2; ++alt) {
    // Large inputs skip the full pass unless the extremal estimate says the box could win.
    if (!direct && !(alt_cost[alt] < box_cost(glm::dvec3(box.half_extents)) * 1.0001)) continue;
    const Obb candidate = fit_to_axes(points, alt_axes[alt]);
    if (cheaper(candidate, box)) box = candidate;
  }
  return box;
}

}  // namespace

Obb obb_from_points(std::span<const glm::vec3> points) {
  return fit_points(points, {}, Effort::full);
}

Obb obb_around_axis(std::span<const glm::vec3> points, const glm::vec3& axis) {
  const glm::dvec3 u(axis);
  if (!(glm::dot(u, u) > 0.0) || !std::isfinite(glm::dot(u, u))) return fit_points(points, {}, Effort::fast);
  if (points.empty()) return Obb{};
  if (!all_finite(points)) return nan_obb();
  // Relative to the mean, as fit_points works: well conditioned for far-away sets.
  glm::dvec3 mean(0.0);
  for (const glm::vec3& p : points) mean += glm::dvec3(p);
  mean /= static_cast<double>(points.size());
  std::vector<glm::dvec3> s;
  s.reserve(points.size());
  for (const glm::vec3& p : points) s.push_back(glm::dvec3(p) - mean);
  Scratch scratch;
  return fit_to_axes(points, orthonormalize(best_around_axis(s, u, scratch).axes));
}

Obb merge(const Obb& a, const Obb& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  std::array<glm::vec3, 16> pts{};
  const auto ca = corners(a);
  const auto cb = corners(b);
  std::copy(ca.begin(), ca.end(), pts.begin());
  std::copy(cb.begin(), cb.end(), pts.begin() + 8);
  const glm::dvec3 hints[6] = {glm::dvec3(a.axes[0]), glm::dvec3(a.axes[1]), glm::dvec3(a.axes[2]),
                               glm::dvec3(b.axes[0]), glm::dvec3(b.axes[1]), glm::dvec3(b.axes[2])};
  Obb m = fit_points(pts, hints, Effort::fast);
  // Either input box, grown to hold the other, is a candidate too (often best for nested boxes).
  for (const Obb* src : {&a, &b}) {
    const Obb alt = fit_to_axes(pts, src->axes);
    if (cheaper(alt, m)) m = alt;
  }
  return m;
}

}  // namespace cullkit
