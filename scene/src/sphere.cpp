// Bounding spheres: Ritter (fast) and Welzl (minimal) construction, exact merge, transformation.
#include <cullkit/scene/sphere.hpp>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace cullkit {

namespace {

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();

bool finite(const glm::vec3& p) noexcept {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

// Pads a radius so that r * r >= d2 survives float rounding in contains(): sqrt, the square and
// the comparison each round by half an ulp, 4 ulp of slack covers them.
float padded_radius(float max_d2) noexcept {
  const float r = std::sqrt(max_d2);
  return r + r * (4.0f * FLT_EPSILON);
}

// Radius that makes every point inside, measured with exactly the expression contains() uses so
// that membership is guaranteed bit for bit, not just up to rounding.
float enclosing_radius(std::span<const glm::vec3> points, const glm::vec3& c) noexcept {
  float max_d2 = 0.0f;
  for (const glm::vec3& p : points) {
    const glm::vec3 d = p - c;
    const float d2 = glm::dot(d, d);
    max_d2 = d2 > max_d2 ? d2 : max_d2;
  }
  return padded_radius(max_d2);
}

// Ritter's growth step: the smallest sphere containing the sphere and p, if p lies outside.
void grow(glm::vec3& c, float& r, const glm::vec3& p) noexcept {
  const glm::vec3 d = p - c;
  const float d2 = glm::dot(d, d);
  if (d2 <= r * r) return;
  const float dist = std::sqrt(d2);
  const float new_r = 0.5f * (r + dist);
  c += d * ((new_r - r) / dist);
  r = new_r;
}

// ---- Welzl support balls (double precision) ----

struct BallD {
  glm::dvec3 c{0.0};
  double r2{-1.0};
};

BallD ball_of_two(const glm::dvec3& a, const glm::dvec3& b) {
  const glm::dvec3 c = 0.5 * (a + b);
  const glm::dvec3 d = a - c;
  return {c, glm::dot(d, d)};
}

// Smallest ball with a, b, c on its boundary (the circumscribed circle's ball); for (nearly)
// collinear points it does not exist, and the ball of the farthest pair encloses all three.
BallD ball_of_three(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  const glm::dvec3 ab = b - a;
  const glm::dvec3 ac = c - a;
  const glm::dvec3 n = glm::cross(ab, ac);
  const double n2 = glm::dot(n, n);
  const double ab2 = glm::dot(ab, ab);
  const double ac2 = glm::dot(ac, ac);
  if (!(n2 > 1e-20 * ab2 * ac2)) {
    const glm::dvec3 bc = c - b;
    const double bc2 = glm::dot(bc, bc);
    if (ab2 >= ac2 && ab2 >= bc2) return ball_of_two(a, b);
    if (ac2 >= bc2) return ball_of_two(a, c);
    return ball_of_two(b, c);
  }
  const glm::dvec3 off = (glm::cross(n, ab) * ac2 + glm::cross(ac, n) * ab2) / (2.0 * n2);
  return {a + off, glm::dot(off, off)};
}

bool inside(const BallD& b, const glm::dvec3& p, double tol) {
  const glm::dvec3 d = p - b.c;
  return glm::dot(d, d) <= b.r2 * (1.0 + tol);
}

// Smallest ball enclosing up to four points, by trying every support subset; used when four
// support points are (nearly) coplanar and the circumsphere is ill-conditioned.
BallD brute_ball(const glm::dvec3* p, int n) {
  BallD best;
  best.r2 = std::numeric_limits<double>::infinity();
  auto consider = [&](const BallD& b) {
    if (b.r2 >= best.r2) return;
    for (int i = 0; i < n; ++i)
      if (!inside(b, p[i], 1e-9)) return;
    best = b;
  };
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      consider(ball_of_two(p[i], p[j]));
      for (int k = j + 1; k < n; ++k) consider(ball_of_three(p[i], p[j], p[k]));
    }
  if (n == 1) best = {p[0], 0.0};
  return best;
}

// Ball with four points on its boundary (circumsphere).
BallD ball_of_four(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& d) {
  const glm::dvec3 u = b - a;
  const glm::dvec3 v = c - a;
  const glm::dvec3 w = d - a;
  // Solve 2 [u v w]^T x = (|u|^2, |v|^2, |w|^2) by Cramer's rule.
  const glm::dvec3 vw = glm::cross(v, w);
  const glm::dvec3 wu = glm::cross(w, u);
  const glm::dvec3 uv = glm::cross(u, v);
  const double det = glm::dot(u, vw);
  const double scale = std::sqrt(glm::dot(u, u) * glm::dot(v, v) * glm::dot(w, w));
  if (!(std::abs(det) > 1e-10 * scale)) {
    const glm::dvec3 pts[4] = {a, b, c, d};
    return brute_ball(pts, 4);
  }
  const glm::dvec3 off = (vw * glm::dot(u, u) + wu * glm::dot(v, v) + uv * glm::dot(w, w)) / (2.0 * det);
  return {a + off, glm::dot(off, off)};
}

BallD ball_of_support(const glm::dvec3* s, int n) {
  switch (n) {
    case 0:
      return BallD{};
    case 1:
      return BallD{s[0], 0.0};
    case 2:
      return ball_of_two(s[0], s[1]);
    case 3:
      return ball_of_three(s[0], s[1], s[2]);
    default:
      return ball_of_four(s[0], s[1], s[2], s[3]);
  }
}

// Welzl's algorithm in Gärtner's move-to-front form over a doubly linked list of points. The
// recursion is over the support set only (depth <= 4), never over the number of points.
class WelzlSolver {
 public:
  explicit WelzlSolver(std::vector<glm::dvec3> pts) : p_(std::move(pts)) {
    const auto n = static_cast<std::uint32_t>(p_.size());
    next_.resize(n);
    prev_.resize(n);
    for (std::uint32_t i = 0; i < n; ++i) {
      next_[i] = i + 1;  // n marks the end.
      prev_[i] = i == 0 ? kNone : i - 1;
    }
    head_ = 0;
  }

  BallD solve() {
    ball_ = BallD{};
    support_n_ = 0;
    mtf(static_cast<std::uint32_t>(p_.size()));
    return ball_;
  }

 private:
  static constexpr std::uint32_t kNone = 0xffffffffu;
  // Relative tolerance for "inside" during the search: rounding of the support balls must not
  // make the search chase points that are inside in exact arithmetic (the final float pass
  // restores strict containment).
  static constexpr double kTol = 1e-12;

  void mtf(std::uint32_t end) {
    ball_ = ball_of_support(support_, support_n_);
    if (support_n_ == 4) return;
    const auto n = static_cast<std::uint32_t>(p_.size());
    for (std::uint32_t k = head_; k != end && k != n;) {
      const std::uint32_t j = k;
      k = next_[k];
      if (ball_.r2 < 0.0 || !inside(ball_, p_[j], kTol)) {
        support_[support_n_++] = p_[j];
        mtf(j);
        --support_n_;
        move_to_front(j);
      }
    }
  }

  void move_to_front(std::uint32_t j) {
    if (j == head_) return;
    const std::uint32_t pj = prev_[j];
    const std::uint32_t nj = next_[j];
    next_[pj] = nj;
    if (nj != p_.size()) prev_[nj] = pj;
    next_[j] = head_;
    prev_[j] = kNone;
    prev_[head_] = j;
    head_ = j;
  }

  std::vector<glm::dvec3> p_;
  std::vector<std::uint32_t> next_, prev_;
  std::uint32_t head_{0};
  glm::dvec3 support_[4];
  int support_n_{0};
  BallD ball_;
};

}  // namespace

Sphere sphere_from_points_ritter(std::span<const glm::vec3> points) noexcept {
  if (points.empty()) return Sphere{};
  // Pass 1: the point farthest from an arbitrary point, and a finiteness check.
  const glm::vec3 p0 = points[0];
  std::size_t far1 = 0;
  float best = -1.0f;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!finite(points[i])) return Sphere{glm::vec3(kNan), kNan};
    const glm::vec3 d = points[i] - p0;
    const float d2 = glm::dot(d, d);
    if (d2 > best) best = d2, far1 = i;
  }
  // Pass 2: the point farthest from that one; the pair spans the initial sphere.
  std::size_t far2 = far1;
  best = -1.0f;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const glm::vec3 d = points[i] - points[far1];
    const float d2 = glm::dot(d, d);
    if (d2 > best) best = d2, far2 = i;
  }
  glm::vec3 c = 0.5f * (points[far1] + points[far2]);
  float r = 0.5f * std::sqrt(best);
  // Pass 3: grow over every point (Ritter 1990).
  for (const glm::vec3& p : points) grow(c, r, p);

  // Refinement (after Ericson, Real-Time Collision Detection 4.3.5): shrink the sphere and regrow
  // it over the points in another order; keep the result when it is smaller. The orders are
  // rotations and reversals of the input, so each pass streams memory sequentially.
  const std::size_t n = points.size();
  constexpr int kPasses = 4;
  for (int pass = 0; pass < kPasses; ++pass) {
    glm::vec3 c2 = c;
    float r2 = r * 0.95f;
    const std::size_t start = n * static_cast<std::size_t>(pass) / kPasses;
    if (pass % 2 == 0) {
      for (std::size_t k = start; k-- > 0;) grow(c2, r2, points[k]);
      for (std::size_t k = n; k-- > start;) grow(c2, r2, points[k]);
    } else {
      for (std::size_t k = start; k < n; ++k) grow(c2, r2, points[k]);
      for (std::size_t k = 0; k < start; ++k) grow(c2, r2, points[k]);
    }
    if (r2 < r) c = c2, r = r2;
  }
  return Sphere{c, enclosing_radius(points, c)};
}

Sphere sphere_from_points_welzl(std::span<const glm::vec3> points) {
  if (points.empty()) return Sphere{};
  std::vector<glm::dvec3> pts;
  pts.reserve(points.size());
  for (const glm::vec3& p : points) {
    if (!finite(p)) return Sphere{glm::vec3(kNan), kNan};
    pts.emplace_back(p);
  }
  // A random order gives the expected O(n) bound; a fixed seed keeps results reproducible.
  std::mt19937_64 rng(0x5eed5eedULL);
  std::shuffle(pts.begin(), pts.end(), rng);
  WelzlSolver solver(std::move(pts));
  const BallD b = solver.solve();
  const glm::vec3 c(b.c);
  return Sphere{c, enclosing_radius(points, c)};
}

Sphere merge(const Sphere& a, const Sphere& b) noexcept {
  if (b.empty()) return a;
  if (a.empty()) return b;
  const glm::vec3 d = b.center - a.center;
  const float dist = std::sqrt(glm::dot(d, d));
  if (dist + b.radius <= a.radius) return a;
  if (dist + a.radius <= b.radius) return b;
  // The merged sphere's diameter runs from a's far side to b's far side.
  const float r = 0.5f * (dist + a.radius + b.radius);
  const glm::vec3 c = a.center + d * ((r - a.radius) / dist);
  return Sphere{c, r + r * (4.0f * FLT_EPSILON)};
}

Sphere merge(std::span<const Sphere> spheres) noexcept {
  Sphere r;
  for (const Sphere& s : spheres) r = merge(r, s);
  return r;
}

Sphere transform(const Sphere& s, const glm::mat4& affine) noexcept {
  if (s.empty()) return s;
  const glm::vec3 c(affine * glm::vec4(s.center, 1.0f));
  const glm::vec3 col[3] = {glm::vec3(affine[0]), glm::vec3(affine[1]), glm::vec3(affine[2])};
  const float c0 = glm::dot(col[0], col[0]);
  const float c1 = glm::dot(col[1], col[1]);
  const float c2 = glm::dot(col[2], col[2]);
  // The ball maps into a ball of radius r * ||M||_2. For rotation times (non-uniform) scale the
  // columns are orthogonal and ||M||_2 is the largest column length. With shear the largest
  // column underestimates ||M||_2, so the smaller of two upper bounds is used instead:
  // the Frobenius norm and sqrt(||M||_1 * ||M||_inf).
  float scale = std::sqrt(std::max(c0, std::max(c1, c2)));
  const float tol = 1e-6f * (c0 + c1 + c2);
  if (std::abs(glm::dot(col[0], col[1])) > tol || std::abs(glm::dot(col[0], col[2])) > tol ||
      std::abs(glm::dot(col[1], col[2])) > tol) {
    float norm1 = 0.0f;     // Largest absolute column sum.
    float norm_inf = 0.0f;  // Largest absolute row sum.
    for (int i = 0; i < 3; ++i) {
      norm1 = std::max(norm1, std::abs(col[i].x) + std::abs(col[i].y) + std::abs(col[i].z));
      norm_inf = std::max(norm_inf, std::abs(col[0][i]) + std::abs(col[1][i]) + std::abs(col[2][i]));
    }
    scale = std::min(std::sqrt(c0 + c1 + c2), std::sqrt(norm1 * norm_inf));
  }
  // Padding covers rounding of the radius and of the mapped centre (relative to its magnitude).
  const float r = s.radius * scale;
  const float centre_slack = (std::abs(c.x) + std::abs(c.y) + std::abs(c.z)) * (2.0f * FLT_EPSILON);
  return Sphere{c, r + r * (8.0f * FLT_EPSILON) + centre_slack};
}

bool contains(const Sphere& s, const glm::vec3& p) noexcept {
  const glm::vec3 d = p - s.center;
  return !s.empty() && glm::dot(d, d) <= s.radius * s.radius;
}

bool overlaps(const Sphere& a, const Sphere& b) noexcept {
  if (a.empty() || b.empty()) return false;
  const glm::vec3 d = b.center - a.center;
  const float r = a.radius + b.radius;
  return glm::dot(d, d) <= r * r;
}

bool overlaps(const Sphere& s, const Aabb& box) noexcept {
  if (s.empty() || box.empty()) return false;
  return distance_squared(box, s.center) <= s.radius * s.radius;
}

Aabb to_aabb(const Sphere& s) noexcept {
  if (s.empty()) return Aabb{};
  return Aabb{s.center - glm::vec3(s.radius), s.center + glm::vec3(s.radius)};
}

}  // namespace cullkit
