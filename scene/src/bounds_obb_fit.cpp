// Tight oriented boxes of point sets (obb_from_points).
#include <cullkit/scene/obb.hpp>

#include <algorithm>
#include <cmath>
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
// same expression contains() uses, so every input point passes contains() exactly.
Obb fit_to_axes(std::span<const glm::vec3> points, const glm::mat3& axes) {
  glm::vec3 lo(std::numeric_limits<float>::infinity());
  glm::vec3 hi(-std::numeric_limits<float>::infinity());
  for (const glm::vec3& p : points) {
    const glm::vec3 q(glm::dot(p, axes[0]), glm::dot(p, axes[1]), glm::dot(p, axes[2]));
    lo = glm::min(lo, q);
    hi = glm::max(hi, q);
  }
  Obb box;
  box.axes = axes;
  const glm::vec3 mid = 0.5f * (lo + hi);
  box.center = axes * mid;
  glm::vec3 h(0.0f);
  for (const glm::vec3& p : points) {
    const glm::vec3 d = p - box.center;
    h = glm::max(h, glm::vec3(std::abs(glm::dot(d, axes[0])), std::abs(glm::dot(d, axes[1])),
                              std::abs(glm::dot(d, axes[2]))));
  }
  box.half_extents = h;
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
  auto consider = [&](glm::dvec2 e) {
    const double len = glm::length(e);
    if (!(len > 0.0)) return;
    e /= len;
    const glm::dvec2 f(-e.y, e.x);
    double elo = std::numeric_limits<double>::infinity();
    double ehi = -elo;
    double flo = elo;
    double fhi = -elo;
    for (std::size_t i = 0; i < h; ++i) {
      const double a = glm::dot(hull[i], e);
      const double b = glm::dot(hull[i], f);
      elo = std::min(elo, a);
      ehi = std::max(ehi, a);
      flo = std::min(flo, b);
      fhi = std::max(fhi, b);
    }
    const double cost = box_cost(glm::dvec3(0.5 * (ehi - elo), 0.5 * (fhi - flo), hu));
    if (cost < best.cost) {
      best.cost = cost;
      const glm::dvec3 x = v * e.x + w * e.y;
      const glm::dvec3 y = v * f.x + w * f.y;
      best.axes = glm::dmat3(x, y, glm::cross(x, y));
    }
  };
  for (std::size_t i = 0; i + 1 < h || (h == 2 && i == 0); ++i) consider(hull[(i + 1) % h] - hull[i]);
  if (h >= 3) consider(hull[0] - hull[h - 1]);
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
  for (double delta = delta_start; delta >= delta_end; delta *= 0.4) {
    for (int round = 0; round < 4; ++round) {
      bool improved = false;
      for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 3; ++j) {
          if (j == k) continue;
          for (double sign : {1.0, -1.0}) {
            const glm::dvec3 u = f.axes[k] * std::cos(delta) + f.axes[j] * (sign * std::sin(delta));
            const Frame g = best_around_axis(s, u, scratch);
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
// directions of a cube.
constexpr double kDirs[13][3] = {{1, 0, 0},  {0, 1, 0},   {0, 0, 1}, {1, 1, 1},  {1, 1, -1},
                                 {1, -1, 1}, {1, -1, -1}, {1, 1, 0}, {1, -1, 0}, {1, 0, 1},
                                 {1, 0, -1}, {0, 1, 1},   {0, 1, -1}};

// Full-quality search on the working set s, seeded with the PCA axes.
Frame search_orientation(std::span<const glm::dvec3> s, const glm::dmat3& pca, Scratch& scratch) {
  std::vector<glm::dvec3> axis_candidates;
  for (int i = 0; i < 3; ++i) axis_candidates.push_back(pca[i]);
  for (const auto& d : kDirs) axis_candidates.push_back(glm::normalize(glm::dvec3(d[0], d[1], d[2])));
  // DiTO's base triangle: the farthest pair of working points and the point farthest from
  // their line; its normal and edges are typical face and edge directions of tight boxes.
  if (s.size() >= 3) {
    std::size_t a = 0;
    std::size_t b = 0;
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
      const double d2 = glm::dot(glm::cross(e0, s[i] - s[a]), glm::cross(e0, s[i] - s[a]));
      if (d2 > best) best = d2, c = i;
    }
    const glm::dvec3 n = glm::cross(e0, s[c] - s[a]);
    for (const glm::dvec3& cand : {n, e0, s[c] - s[a], s[c] - s[b]}) {
      if (glm::dot(cand, cand) > 0.0) axis_candidates.push_back(glm::normalize(cand));
    }
  }
  // Two best distinct starts, each refined by the local search.
  Frame first;
  Frame second;
  for (const glm::dvec3& u : axis_candidates) {
    const Frame f = best_around_axis(s, u, scratch);
    if (f.cost < first.cost) {
      second = first;
      first = f;
    } else if (f.cost < second.cost) {
      second = f;
    }
  }
  Frame best = local_search(s, first, scratch, 0.2, 1e-3);
  if (second.cost < std::numeric_limits<double>::infinity()) {
    const Frame other = local_search(s, second, scratch, 0.2, 1e-3);
    if (other.cost < best.cost) best = other;
  }
  return best;
}

// Working sets up to this size are searched directly; larger inputs are reduced to extremal
// points (DiTO) plus the points that touch the box in later rounds.
constexpr std::size_t kDirectLimit = 128;

void add_extremes(std::span<const glm::vec3> points, std::span<const glm::dvec3> dirs,
                  std::vector<glm::dvec3>& out) {
  std::vector<std::size_t> lo_idx(dirs.size(), 0);
  std::vector<std::size_t> hi_idx(dirs.size(), 0);
  std::vector<float> lo(dirs.size(), std::numeric_limits<float>::infinity());
  std::vector<float> hi(dirs.size(), -std::numeric_limits<float>::infinity());
  std::vector<glm::vec3> fd(dirs.begin(), dirs.end());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const glm::vec3& p = points[i];
    for (std::size_t k = 0; k < fd.size(); ++k) {
      const float t = glm::dot(p, fd[k]);
      if (t < lo[k]) lo[k] = t, lo_idx[k] = i;
      if (t > hi[k]) hi[k] = t, hi_idx[k] = i;
    }
  }
  for (std::size_t k = 0; k < dirs.size(); ++k) {
    out.emplace_back(points[lo_idx[k]]);
    out.emplace_back(points[hi_idx[k]]);
  }
}

void dedupe(std::vector<glm::dvec3>& s) {
  std::sort(s.begin(), s.end(), [](const glm::dvec3& a, const glm::dvec3& b) {
    return a.x < b.x || (a.x == b.x && (a.y < b.y || (a.y == b.y && a.z < b.z)));
  });
  s.erase(std::unique(s.begin(), s.end()), s.end());
}

}  // namespace

Obb obb_from_points(std::span<const glm::vec3> points) {
  if (points.empty()) return Obb{};
  for (const glm::vec3& p : points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      Obb bad;
      bad.center = glm::vec3(std::numeric_limits<float>::quiet_NaN());
      bad.half_extents = glm::vec3(std::numeric_limits<float>::quiet_NaN());
      return bad;
    }
  }
  glm::dmat3 pca;
  const glm::dvec3 mean = pca_mean_and_axes(points, pca);
  Scratch scratch;
  // Work relative to the mean: keeps the double arithmetic well conditioned for far-away sets.
  std::vector<glm::dvec3> s;
  if (points.size() <= kDirectLimit) {
    for (const glm::vec3& p : points) s.push_back(glm::dvec3(p) - mean);
  } else {
    std::vector<glm::dvec3> dirs;
    for (const auto& d : kDirs) dirs.push_back(glm::normalize(glm::dvec3(d[0], d[1], d[2])));
    for (int i = 0; i < 3; ++i) dirs.push_back(pca[i]);
    add_extremes(points, dirs, s);
    for (glm::dvec3& p : s) p -= mean;
  }
  dedupe(s);
  Frame best = search_orientation(s, pca, scratch);
  Obb box = fit_to_axes(points, orthonormalize(best.axes));
  if (points.size() > kDirectLimit) {
    // Active-set rounds: the working set may miss points that stick out of the box found for
    // it; add the points touching the true box and re-search locally while that helps.
    for (int round = 0; round < 3; ++round) {
      const std::size_t before = s.size();
      std::vector<glm::dvec3> dirs(3);
      for (int i = 0; i < 3; ++i) dirs[static_cast<std::size_t>(i)] = glm::dvec3(box.axes[i]);
      std::vector<glm::dvec3> extra;
      add_extremes(points, dirs, extra);
      for (glm::dvec3& p : extra) s.push_back(p - mean);
      dedupe(s);
      if (s.size() == before) break;
      best.cost = frame_cost(s, best.axes);
      best = local_search(s, best, scratch, 0.05, 1e-3);
      const Obb next = fit_to_axes(points, orthonormalize(best.axes));
      if (box_cost(glm::dvec3(next.half_extents)) < box_cost(glm::dvec3(box.half_extents))) box = next;
    }
  }
  // The axis-aligned and PCA boxes are cheap to check and guard against a poor local optimum.
  for (const glm::mat3& axes : {glm::mat3(1.0f), orthonormalize(pca)}) {
    const Obb alt = fit_to_axes(points, axes);
    if (box_cost(glm::dvec3(alt.half_extents)) < box_cost(glm::dvec3(box.half_extents))) box = alt;
  }
  return box;
}

}  // namespace cullkit
