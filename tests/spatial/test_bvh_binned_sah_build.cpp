// Binned-SAH BVH build against a brute-force recomputation: at every inner node, the chosen split
// costs no more than the cheapest of all k - 1 planes per axis (bins and costs recomputed from
// the node's primitives in double precision), inner nodes of at most max_leaf_size primitives
// are cheaper split than as leaves and such leaves are cheaper as leaves, and every node box is
// exactly the union of its primitives' boxes. Inputs cover the small-node path (<= 7
// primitives), serial binning and the parallel binning and partition (>= 32768 primitives).
#include <cullkit/spatial/bvh.hpp>

#include "spatial_test_support.hpp"
#include "test_data.hpp"

#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace {

using namespace cullkit;

struct Range {
  std::uint32_t begin, end;
};

// Leaf-slot range of every node's subtree, from the leaves' ranges.
std::vector<Range> subtree_ranges(const Bvh& bvh) {
  const auto nodes = bvh.nodes();
  std::vector<Range> r(nodes.size());
  for (std::size_t i = nodes.size(); i-- > 0;) {
    if (nodes[i].count > 0) {
      r[i] = {nodes[i].first, nodes[i].first + nodes[i].count};
    } else {
      r[i] = {r[i + 1].begin, r[nodes[i].first].end};
    }
  }
  return r;
}

double area_d(const Aabb& b) {
  if (b.empty()) return 0.0;
  const double x = double(b.max.x) - b.min.x, y = double(b.max.y) - b.min.y, z = double(b.max.z) - b.min.z;
  return 2.0 * (x * y + y * z + z * x);
}

// The builder's bin of centroid coordinate c on an axis with origin lo and k / extent = scale
// (float, as the builder maps them; out-of-range values go to the last bin).
std::uint32_t bin_of(float c, float lo, float scale, std::uint32_t k) {
  const float t = (c - lo) * scale;
  if (!(t >= 0.0f) || !(t < static_cast<float>(k))) return k - 1;
  return std::min(k - 1, static_cast<std::uint32_t>(t));
}

// Cheapest binned plane of the primitives `p` (area-weighted counts, double); infinity when the
// centroids coincide.
double cheapest_plane(std::span<const Aabb> p, std::uint32_t k) {
  Aabb cb;
  for (const Aabb& b : p) cb.expand(b.center());
  double best = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const float ext = cb.max[a] - cb.min[a];
    if (!(ext > 0.0f)) continue;
    const float scale = static_cast<float>(k) / ext;
    for (std::uint32_t s = 1; s < k; ++s) {
      Aabb l, r;
      std::size_t nl = 0, nr = 0;
      for (const Aabb& b : p) {
        if (bin_of(b.center()[a], cb.min[a], scale, k) < s) {
          l.expand(b);
          ++nl;
        } else {
          r.expand(b);
          ++nr;
        }
      }
      if (nl == 0 || nr == 0) continue;
      best = std::min(best, area_d(l) * double(nl) + area_d(r) * double(nr));
    }
  }
  return best;
}

Aabb union_of(std::span<const Aabb> p) {
  Aabb u;
  for (const Aabb& b : p) u.expand(b);
  return u;
}

// expect_leaf_checks: the input is dense enough that some leaves hold several primitives (so the
// leaf rule is exercised, not only the split rule).
void expect_binned_sah_tree(const Bvh& bvh, std::size_t n, bool expect_leaf_checks = false) {
  const BvhConfig& cfg = bvh.config();
  const auto nodes = bvh.nodes();
  const auto bounds = bvh.leaf_bounds();
  ASSERT_EQ(bounds.size(), n);
  const std::vector<Range> ranges = subtree_ranges(bvh);
  ASSERT_EQ(ranges[0].begin, 0u);
  ASSERT_EQ(ranges[0].end, n);
  const double rel = 1e-5;  // the builder sums its SAH in float
  std::size_t inner_checked = 0, leaves_checked = 0;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const Range r = ranges[i];
    const auto prims = bounds.subspan(r.begin, r.end - r.begin);
    const Aabb u = union_of(prims);
    ASSERT_EQ(nodes[i].box.min, u.min) << "node " << i << " box is not the union of its primitives";
    ASSERT_EQ(nodes[i].box.max, u.max) << "node " << i << " box is not the union of its primitives";
    const double count = double(prims.size());
    const double best = prims.size() > 1 ? cheapest_plane(prims, cfg.bins) : 0.0;
    const double node_area = area_d(u);
    if (nodes[i].count > 0) {
      EXPECT_LE(nodes[i].count, cfg.max_leaf_size) << "leaf " << i;
      if (prims.size() > 1 && std::isfinite(best) && node_area > 0.0) {
        // Made a leaf: the leaf was no costlier than the best split.
        const double split_cost = cfg.traversal_cost + cfg.intersection_cost * best / node_area;
        EXPECT_LE(cfg.intersection_cost * count, split_cost * (1.0 + rel)) << "leaf " << i;
        ++leaves_checked;
      }
      continue;
    }
    const Range left = ranges[i + 1], right = ranges[nodes[i].first];
    ASSERT_EQ(left.begin, r.begin);
    ASSERT_EQ(left.end, right.begin);
    ASSERT_EQ(right.end, r.end);
    if (!std::isfinite(best)) continue;  // coincident centroids: halved by position
    const auto lp = bounds.subspan(left.begin, left.end - left.begin);
    const auto rp = bounds.subspan(right.begin, right.end - right.begin);
    const double actual = area_d(union_of(lp)) * double(lp.size()) + area_d(union_of(rp)) * double(rp.size());
    EXPECT_LE(actual, best * (1.0 + rel)) << "node " << i << " (" << prims.size() << " primitives)";
    EXPECT_GE(actual, best * (1.0 - rel)) << "node " << i << " split is cheaper than any binned plane";
    if (prims.size() <= cfg.max_leaf_size && node_area > 0.0) {
      const double split_cost = cfg.traversal_cost + cfg.intersection_cost * best / node_area;
      EXPECT_LE(split_cost, cfg.intersection_cost * count * (1.0 + rel)) << "node " << i;
    }
    ++inner_checked;
  }
  EXPECT_GT(inner_checked, 0u);
  if (expect_leaf_checks) {
    EXPECT_GT(leaves_checked, 0u);
  }
}

// Triangles of a bumpy height-field grid (a coherent mesh, like scanned or tessellated models).
std::vector<BoxPrimitive> grid_triangle_boxes(int side) {
  std::vector<BoxPrimitive> out;
  auto h = [](int x, int y) { return 3.0f * std::sin(0.11f * float(x)) * std::cos(0.07f * float(y)); };
  for (int y = 0; y < side; ++y) {
    for (int x = 0; x < side; ++x) {
      const glm::vec3 p00(float(x), h(x, y), float(y)), p10(float(x + 1), h(x + 1, y), float(y));
      const glm::vec3 p01(float(x), h(x, y + 1), float(y + 1)),
          p11(float(x + 1), h(x + 1, y + 1), float(y + 1));
      for (const auto& tri : {std::array{p00, p10, p11}, std::array{p00, p11, p01}}) {
        Aabb b;
        for (const glm::vec3& v : tri) b.expand(v);
        out.push_back({static_cast<PrimitiveId>(out.size()), b});
      }
    }
  }
  return out;
}

TEST(BvhBinnedSahBuild, SmallInputsTakeTheCheapestPlanes) {
  for (std::size_t n = 2; n <= 40; ++n) {
    const auto prims = cullkit::test::random_boxes(n, static_cast<std::uint32_t>(100 + n));
    const Bvh bvh = Bvh::build(prims);
    expect_binned_sah_tree(bvh, n);
  }
}

TEST(BvhBinnedSahBuild, RandomBoxesTakeTheCheapestPlanes) {
  const std::size_t n = 6000 / static_cast<std::size_t>(cullkit::test::sanitizer_divisor());
  const auto prims = cullkit::test::random_boxes(n, 11);
  expect_binned_sah_tree(Bvh::build(prims), n);
  BvhConfig cfg;
  cfg.bins = 7;  // an odd count, and bins below the small-node path's sizes
  cfg.max_leaf_size = 2;
  expect_binned_sah_tree(Bvh::build(prims, cfg), n);
}

TEST(BvhBinnedSahBuild, LargeMeshTakesTheCheapestPlanesOnAnyThreadCount) {
  // 2 * 150^2 = 45000 triangles: the root and its children bin and partition in parallel.
  const int side = cullkit::test::sanitizer_divisor() > 1 ? 130 : 150;
  const auto prims = grid_triangle_boxes(side);
  for (const int threads : {1, 2}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(threads));
    const Bvh bvh = Bvh::build(prims);
    expect_binned_sah_tree(bvh, prims.size(), true);
  }
}

TEST(BvhBinnedSahBuild, DuplicatesAndFlatInputStayExact) {
  // Pairs of coincident boxes on a plane: zero extent on y, many equal centroids.
  std::vector<BoxPrimitive> prims;
  for (int i = 0; i < 3000; ++i) {
    const glm::vec3 c(float(i % 37), 0.0f, float(i % 53));
    prims.push_back({static_cast<PrimitiveId>(i),
                     Aabb{c - glm::vec3(0.5f, 0.0f, 0.5f), c + glm::vec3(0.5f, 0.0f, 0.5f)}});
  }
  const Bvh bvh = Bvh::build(prims);
  const std::vector<Range> ranges = subtree_ranges(bvh);
  for (std::size_t i = 0; i < bvh.nodes().size(); ++i) {
    const Aabb u = union_of(bvh.leaf_bounds().subspan(ranges[i].begin, ranges[i].end - ranges[i].begin));
    ASSERT_EQ(bvh.nodes()[i].box.min, u.min);
    ASSERT_EQ(bvh.nodes()[i].box.max, u.max);
  }
  std::vector<PrimitiveId> ids(bvh.leaf_ids().begin(), bvh.leaf_ids().end());
  std::sort(ids.begin(), ids.end());
  for (std::size_t i = 0; i < ids.size(); ++i) ASSERT_EQ(ids[i], i) << "every primitive once";
}

}  // namespace
