// Binned-SAH BVH construction after I. Wald, "On fast construction of SAH-based bounding volume
// hierarchies", IEEE Symposium on Interactive Ray Tracing 2007: every node projects its
// primitives' centroids into k bins per axis (one pass, each primitive adds its box to one bin
// per axis), sweeps the bins from both ends to evaluate the k - 1 SAH split planes per axis, and
// partitions at the cheapest plane; large nodes bin and partition in parallel, and the two
// subtrees of a large node are built as parallel tasks (Wald's "horizontal" then "vertical"
// parallelism).
//
// Layout of the work, for speed: the primitives are 32-byte records (box and input index) in a
// flat array that the partition reorders, so every pass streams through memory instead of
// gathering boxes through an index array; the 4-float box halves are SSE2 registers, so binning
// a primitive into all three axes is one centroid, one bin-index conversion and three min/max
// pairs. The partition is stable and out of place, alternating between two arrays level by
// level: a node's children are then contiguous, in input order within each side, with one read
// and one write per primitive. A child's box is the union of its side's bins (exact: the bins
// hold the primitive boxes) and its centroid bounds are gathered by the partition pass, so no
// node ever re-reads its primitives to bound them. Scratch is allocated once per build.
//
// Determinism across thread counts: the subtree over primitive range [b, e) writes its nodes to
// slots computed from the range alone (a binary tree over n primitives has at most 2n - 1
// nodes: the left child of slot i over [b, e) split at m is i + 1, the right child
// i + 2 (m - b)); bin reductions use only min/max and integer sums (exact, so in any order),
// and the parallel partition cuts the range into fixed-size blocks whose output offsets are
// prefix sums of the blocks' counts, so its output is the sequential stable partition. The
// same input gives the same tree and the same leaf order for any number of threads.
#include "bvh_binned_sah_build.hpp"

#include "build_input.hpp"

#include <cullkit/spatial/build_error.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_reduce.h>
#include <tbb/partitioner.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <numeric>
#include <string>

#if defined(__SSE2__) || defined(_M_X64)
#include <emmintrin.h>
#define CULLKIT_BINNED_SAH_SSE2 1
#endif

#if defined(__GNUC__) || defined(__clang__)
#define CULLKIT_NOINLINE __attribute__((noinline))
#else
#define CULLKIT_NOINLINE
#endif

namespace cullkit::detail {

namespace {

constexpr std::uint32_t max_bins = 64;
// Nodes from this size bin and partition in parallel (smaller ones are not worth a task split).
constexpr std::uint32_t parallel_node_threshold = 1u << 15;
// Fixed block of the parallel passes: a constant (not a function of the thread count) so that
// the block decomposition, and with it the partition's output, is the same for any thread count.
constexpr std::uint32_t block_size = 1u << 13;
// Nodes up to this size take the sort-based split search (find_split_small).
constexpr std::uint32_t small_node_threshold = 7;
// Subtrees from this size are built as separate tasks.
constexpr std::uint32_t parallel_subtree_threshold = 1u << 12;

// ---- 4-float helpers: SSE2 (the x86-64 baseline) or plain lane loops ---------------------------
#if defined(CULLKIT_BINNED_SAH_SSE2)
struct V4 {
  __m128 v;
};
inline V4 load(const float* p) noexcept {
  return {_mm_load_ps(p)};
}
inline void store(float* p, V4 a) noexcept {
  _mm_store_ps(p, a.v);
}
inline V4 splat(float x) noexcept {
  return {_mm_set1_ps(x)};
}
inline V4 vmin(V4 a, V4 b) noexcept {
  return {_mm_min_ps(a.v, b.v)};
}
inline V4 vmax(V4 a, V4 b) noexcept {
  return {_mm_max_ps(a.v, b.v)};
}
inline V4 add(V4 a, V4 b) noexcept {
  return {_mm_add_ps(a.v, b.v)};
}
inline V4 sub(V4 a, V4 b) noexcept {
  return {_mm_sub_ps(a.v, b.v)};
}
inline V4 mul(V4 a, V4 b) noexcept {
  return {_mm_mul_ps(a.v, b.v)};
}
inline V4 div(V4 a, V4 b) noexcept {
  return {_mm_div_ps(a.v, b.v)};
}
// x, y, z of a, w = 0 (the w lane of a BuildPrim's lower half is its index, whose bits may be a
// denormal float; zeroing it keeps the arithmetic on the fast path).
inline V4 xyz(V4 a) noexcept {
  const __m128 mask = _mm_castsi128_ps(_mm_set_epi32(0, -1, -1, -1));
  return {_mm_and_ps(a.v, mask)};
}
// Per lane: mask ? a : b, with mask lanes all ones or all zeros.
inline V4 select(V4 mask, V4 a, V4 b) noexcept {
  return {_mm_or_ps(_mm_and_ps(mask.v, a.v), _mm_andnot_ps(mask.v, b.v))};
}
// All-ones lanes where a > b.
inline V4 greater(V4 a, V4 b) noexcept {
  return {_mm_cmpgt_ps(a.v, b.v)};
}
// Per lane: u = trunc(a) as uint32 (a lane outside int32 gives 2^31, like cvttps2dq's INT32_MIN),
// out = u < k ? u : k - 1.
inline void bin_indices(V4 a, std::uint32_t k, std::uint32_t out[4]) noexcept {
  const __m128i t = _mm_cvttps_epi32(a.v);
  const __m128i last = _mm_set1_epi32(static_cast<int>(k - 1));
  const __m128i bad = _mm_or_si128(_mm_cmpgt_epi32(t, last), _mm_cmplt_epi32(t, _mm_setzero_si128()));
  _mm_store_si128(reinterpret_cast<__m128i*>(out),
                  _mm_or_si128(_mm_and_si128(bad, last), _mm_andnot_si128(bad, t)));
}
#else
struct alignas(16) V4 {
  float v[4];
};
inline V4 load(const float* p) noexcept {
  return {{p[0], p[1], p[2], p[3]}};
}
inline void store(float* p, V4 a) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = a.v[i];
}
inline V4 splat(float x) noexcept {
  return {{x, x, x, x}};
}
inline V4 vmin(V4 a, V4 b) noexcept {
  for (int i = 0; i < 4; ++i) a.v[i] = a.v[i] < b.v[i] ? a.v[i] : b.v[i];
  return a;
}
inline V4 vmax(V4 a, V4 b) noexcept {
  for (int i = 0; i < 4; ++i) a.v[i] = a.v[i] > b.v[i] ? a.v[i] : b.v[i];
  return a;
}
inline V4 add(V4 a, V4 b) noexcept {
  for (int i = 0; i < 4; ++i) a.v[i] += b.v[i];
  return a;
}
inline V4 sub(V4 a, V4 b) noexcept {
  for (int i = 0; i < 4; ++i) a.v[i] -= b.v[i];
  return a;
}
inline V4 mul(V4 a, V4 b) noexcept {
  for (int i = 0; i < 4; ++i) a.v[i] *= b.v[i];
  return a;
}
inline V4 div(V4 a, V4 b) noexcept {
  for (int i = 0; i < 4; ++i) a.v[i] /= b.v[i];
  return a;
}
inline V4 xyz(V4 a) noexcept {
  a.v[3] = 0.0f;
  return a;
}
inline V4 select(V4 mask, V4 a, V4 b) noexcept {
  for (int i = 0; i < 4; ++i) {
    std::uint32_t m, x, y;
    std::memcpy(&m, &mask.v[i], 4);
    std::memcpy(&x, &a.v[i], 4);
    std::memcpy(&y, &b.v[i], 4);
    x = (m & x) | (~m & y);
    std::memcpy(&a.v[i], &x, 4);
  }
  return a;
}
inline V4 greater(V4 a, V4 b) noexcept {
  V4 r;
  for (int i = 0; i < 4; ++i) {
    const std::uint32_t m = a.v[i] > b.v[i] ? 0xffffffffu : 0u;
    std::memcpy(&r.v[i], &m, 4);
  }
  return r;
}
inline void bin_indices(V4 a, std::uint32_t k, std::uint32_t out[4]) noexcept {
  for (int i = 0; i < 4; ++i) {
    const float x = a.v[i];
    const auto u = x > -2147483648.0f && x < 2147483648.0f
                       ? static_cast<std::uint32_t>(static_cast<std::int32_t>(x))
                       : std::uint32_t{1} << 31;
    out[i] = u < k ? u : k - 1;
  }
}
#endif

inline float lane(V4 a, int i) noexcept {
  alignas(16) float f[4];
  store(f, a);
  return f[i];
}

// Surface area 2(xy + yz + zx) of [lo, hi] in the operation order of detail::area (so the SAH
// decisions match it bit for bit); callers never pass an empty box.
inline float area(V4 lo, V4 hi) noexcept {
  alignas(16) float s[4];
  store(s, sub(hi, lo));
  return 2.0f * (s[0] * s[1] + s[1] * s[2] + s[2] * s[0]);
}

inline V4 all_ones() noexcept {
  const std::uint32_t ones = 0xffffffffu;
  float f;
  std::memcpy(&f, &ones, 4);
  return splat(f);
}
inline V4 pos_inf() noexcept {
  return splat(std::numeric_limits<float>::infinity());
}
inline V4 neg_inf() noexcept {
  return splat(-std::numeric_limits<float>::infinity());
}

// Box and centroid bounds of a set of primitives.
struct Extent {
  V4 lo{pos_inf()}, hi{neg_inf()};    // union of the boxes
  V4 clo{pos_inf()}, chi{neg_inf()};  // bounds of the centroids

  void add_centroid(V4 c) noexcept {
    clo = vmin(clo, c);
    chi = vmax(chi, c);
  }
  void add_extent(const Extent& o) noexcept {
    lo = vmin(lo, o.lo);
    hi = vmax(hi, o.hi);
    clo = vmin(clo, o.clo);
    chi = vmax(chi, o.chi);
  }
};

// Centroid (lo + hi) / 2 of a primitive, as Aabb::center() computes it; w = 0.
inline V4 centroid(V4 lo, V4 hi) noexcept {
  return mul(add(lo, hi), splat(0.5f));
}

// Maps centroids to bins: bin = min(k - 1, trunc((c - origin) * scale)) per axis, with scale =
// k / extent (0 on a flat axis, so every centroid lands in bin 0 there).
struct BinMap {
  V4 origin, scale;
  std::uint32_t k;

  BinMap(const Extent& x, std::uint32_t bins) : origin(x.clo), scale(splat(0.0f)), k(bins) {
    const V4 ext = xyz(sub(x.chi, x.clo));
    // k / ext on the axes with extent, 0 elsewhere (a lane-wise IEEE division, as the scalar one).
    const V4 zero = splat(0.0f);
    const V4 has_extent = greater(ext, zero);
    scale = select(has_extent, div(splat(static_cast<float>(k)), select(has_extent, ext, splat(1.0f))), zero);
  }
  // Bin per axis (lanes 0-2). A lane that overflows int32 (a denormal extent) goes to the last
  // bin; the binning and the partition share this mapping, so they always agree.
  void bins_of(V4 c, std::uint32_t out[4]) const noexcept { bin_indices(mul(sub(c, origin), scale), k, out); }
};

// k bins per axis: box union and primitive count.
struct Bins {
  V4 lo[3][max_bins];
  V4 hi[3][max_bins];
  std::uint32_t count[3][max_bins];
  std::uint32_t k;

  explicit Bins(std::uint32_t bins) : k(bins) {
    for (int a = 0; a < 3; ++a) {
      for (std::uint32_t s = 0; s < k; ++s) {
        lo[a][s] = pos_inf();
        hi[a][s] = neg_inf();
        count[a][s] = 0;
      }
    }
  }
  void add(const BuildPrim* prims, std::uint32_t b, std::uint32_t e, const BinMap& map) noexcept {
    for (std::uint32_t i = b; i < e; ++i) {
      const V4 plo = xyz(load(prims[i].lo));
      const V4 phi = load(prims[i].hi);
      alignas(16) std::uint32_t s[4];
      map.bins_of(centroid(plo, phi), s);
      for (int a = 0; a < 3; ++a) {
        lo[a][s[a]] = vmin(lo[a][s[a]], plo);
        hi[a][s[a]] = vmax(hi[a][s[a]], phi);
        ++count[a][s[a]];
      }
    }
  }
  void merge(const Bins& o) noexcept {
    for (int a = 0; a < 3; ++a) {
      for (std::uint32_t s = 0; s < k; ++s) {
        lo[a][s] = vmin(lo[a][s], o.lo[a][s]);
        hi[a][s] = vmax(hi[a][s], o.hi[a][s]);
        count[a][s] += o.count[a][s];
      }
    }
  }
};

// The chosen split: axis < 0 when no plane separates the centroids.
struct Split {
  int axis{-1};
  std::uint32_t plane{0};  // bins [0, plane) go left
  std::uint32_t left_count{0};
  float cost{std::numeric_limits<float>::infinity()};  // area-weighted counts of both sides
  V4 left_lo{pos_inf()}, left_hi{neg_inf()}, right_lo{pos_inf()}, right_hi{neg_inf()};
};

class Builder {
 public:
  Builder(const BvhConfig& config, BuildPrim* main, BuildPrim* other, BinnedSahBuild::SlotNode* slots)
      : cfg_(config), k_(std::clamp(config.bins, 4u, max_bins)), main_(main), other_(other), slots_(slots) {}

  // Builds the subtree over [b, e) (its primitives in `in_other` ? other : main, bounded by x)
  // into slots from `slot`; returns its node count. Leaves leave their primitives in main.
  std::uint32_t build(std::uint32_t b, std::uint32_t e, std::uint32_t slot, std::uint32_t depth,
                      bool in_other, const Extent& x) {
    const std::uint32_t n = e - b;
    BuildPrim* src = in_other ? other_ : main_;
    if (n == 1 || depth >= cfg_.max_depth) return leaf(b, e, slot, in_other, x);
    std::vector<std::uint32_t> block_lefts;  // parallel nodes: left primitives per block
    const Split split = find_split(src, b, e, x, block_lefts);
    const float node_area = area(x.lo, x.hi);
    const float leaf_cost = cfg_.intersection_cost * static_cast<float>(n);
    const float split_cost =
        split.axis < 0 ? std::numeric_limits<float>::infinity()
                       : cfg_.traversal_cost +
                             cfg_.intersection_cost *
                                 (node_area > 0.0f ? split.cost / node_area : 0.5f * static_cast<float>(n));
    if (n <= cfg_.max_leaf_size && leaf_cost <= split_cost) return leaf(b, e, slot, in_other, x);

    Extent left, right;
    std::uint32_t m;
    bool child_in_other;
    if (split.axis >= 0) {
      m = b + split.left_count;
      BuildPrim* dst = in_other ? main_ : other_;
      partition(src, dst, b, e, m, split, x, block_lefts, left, right);
      left.lo = split.left_lo;
      left.hi = split.left_hi;
      right.lo = split.right_lo;
      right.hi = split.right_hi;
      child_in_other = !in_other;
    } else {
      // All centroids coincide: halve the range by position, in place.
      m = b + n / 2;
      left = extent_of(src, b, m);
      right = extent_of(src, m, e);
      child_in_other = in_other;
    }
    BinnedSahBuild::SlotNode& node = slots_[slot];
    write_box(node, x);
    node.count = 0;
    node.right = slot + 2 * (m - b);
    const std::uint32_t right_slot = node.right;
    std::uint32_t left_nodes = 0, right_nodes = 0;
    auto build_left = [&] { left_nodes = build(b, m, slot + 1, depth + 1, child_in_other, left); };
    auto build_right = [&] { right_nodes = build(m, e, right_slot, depth + 1, child_in_other, right); };
    if (n >= parallel_subtree_threshold) {
      tbb::parallel_invoke(build_left, build_right);
    } else {
      build_left();
      build_right();
    }
    return 1 + left_nodes + right_nodes;
  }

  // Box and centroid bounds of src[b, e) (in parallel for large ranges).
  static Extent extent_of(const BuildPrim* src, std::uint32_t b, std::uint32_t e) {
    auto body = [src](std::uint32_t lo, std::uint32_t hi, Extent acc) {
      for (std::uint32_t i = lo; i < hi; ++i) {
        const V4 plo = xyz(load(src[i].lo));
        const V4 phi = load(src[i].hi);
        acc.lo = vmin(acc.lo, plo);
        acc.hi = vmax(acc.hi, phi);
        acc.add_centroid(centroid(plo, phi));
      }
      return acc;
    };
    if (e - b < parallel_node_threshold) return body(b, e, Extent{});
    return tbb::parallel_reduce(
        tbb::blocked_range<std::uint32_t>(b, e, block_size), Extent{},
        [&](const tbb::blocked_range<std::uint32_t>& r, Extent acc) { return body(r.begin(), r.end(), acc); },
        [](Extent a, const Extent& c) {
          a.add_extent(c);
          return a;
        });
  }

 private:
  static void write_box(BinnedSahBuild::SlotNode& node, const Extent& x) noexcept {
    alignas(16) float lo[4], hi[4];
    store(lo, x.lo);
    store(hi, x.hi);
    std::memcpy(node.lo, lo, sizeof node.lo);
    std::memcpy(node.hi, hi, sizeof node.hi);
  }

  std::uint32_t leaf(std::uint32_t b, std::uint32_t e, std::uint32_t slot, bool in_other, const Extent& x) {
    BinnedSahBuild::SlotNode& node = slots_[slot];
    write_box(node, x);
    node.count = e - b;
    node.right = 0;
    if (in_other) std::copy(other_ + b, other_ + e, main_ + b);
    return 1;
  }

  // Bins src[b, e) and returns the cheapest plane. Not inlined into build(): the bins (several
  // KiB) then live only in this frame, not in every frame of the recursion.
  // Large nodes bin per fixed block and keep each block's counts, so that once the plane is
  // chosen `block_lefts` gets every block's left count and the parallel partition needs no
  // counting pass of its own.
  CULLKIT_NOINLINE Split find_split(const BuildPrim* src, std::uint32_t b, std::uint32_t e, const Extent& x,
                                    std::vector<std::uint32_t>& block_lefts) const {
    Split best;
    alignas(16) float clo[4], chi[4];
    store(clo, x.clo);
    store(chi, x.chi);
    if (!(chi[0] > clo[0] || chi[1] > clo[1] || chi[2] > clo[2])) return best;
    const BinMap map(x, k_);
    if (e - b <= small_node_threshold) return find_split_small(src, b, e, map, clo, chi);
    Bins bins(k_);
    std::vector<std::uint32_t> block_counts;  // [block][axis][bin]
    const std::uint32_t blocks = (e - b + block_size - 1) / block_size;
    if (e - b < parallel_node_threshold) {
      bins.add(src, b, e, map);
    } else {
      block_counts.resize(std::size_t{blocks} * 3 * k_);
      bins = tbb::parallel_reduce(
          tbb::blocked_range<std::uint32_t>(0, blocks, 1), Bins(k_),
          [&](const tbb::blocked_range<std::uint32_t>& r, Bins acc) {
            for (std::uint32_t j = r.begin(); j < r.end(); ++j) {
              const std::uint32_t lo = b + j * block_size, hi = std::min(e, lo + block_size);
              Bins local(k_);
              local.add(src, lo, hi, map);
              for (std::uint32_t a = 0; a < 3; ++a) {
                std::copy(local.count[a], local.count[a] + k_, &block_counts[(std::size_t{j} * 3 + a) * k_]);
              }
              acc.merge(local);
            }
            return acc;
          },
          [](Bins a, const Bins& c) {
            a.merge(c);
            return a;
          });
    }
    // The sweep visits only non-empty bins: the planes between two non-empty bins all make the
    // same partition at the same cost, and the plane kept for it (the one just left of the right
    // bin) is the one a sweep over every bin from the right keeps with its strict '<'. Small
    // nodes, the majority, have far fewer non-empty bins than k.
    const std::uint32_t n = e - b;
    for (int a = 0; a < 3; ++a) {
      if (!(chi[a] > clo[a])) continue;
      std::uint32_t used[max_bins];
      std::uint32_t m = 0;
      for (std::uint32_t s = 0; s < k_; ++s) {
        used[m] = s;
        m += bins.count[a][s] > 0 ? 1u : 0u;
      }
      float left_cost[max_bins];
      V4 lo = pos_inf(), hi = neg_inf();
      std::uint32_t count = 0;
      for (std::uint32_t j = 0; j + 1 < m; ++j) {
        const std::uint32_t s = used[j];
        lo = vmin(lo, bins.lo[a][s]);
        hi = vmax(hi, bins.hi[a][s]);
        count += bins.count[a][s];
        left_cost[j] = area(lo, hi) * static_cast<float>(count);
      }
      lo = pos_inf();
      hi = neg_inf();
      count = 0;
      for (std::uint32_t j = m; j-- > 1;) {
        const std::uint32_t s = used[j];
        lo = vmin(lo, bins.lo[a][s]);
        hi = vmax(hi, bins.hi[a][s]);
        count += bins.count[a][s];
        const float cost = left_cost[j - 1] + area(lo, hi) * static_cast<float>(count);
        if (cost < best.cost) {
          best.cost = cost;
          best.axis = a;
          best.plane = s;
          best.left_count = n - count;
          best.right_lo = lo;
          best.right_hi = hi;
        }
      }
    }
    if (best.axis >= 0) {
      for (std::uint32_t s = 0; s < best.plane; ++s) {
        best.left_lo = vmin(best.left_lo, bins.lo[best.axis][s]);
        best.left_hi = vmax(best.left_hi, bins.hi[best.axis][s]);
      }
    }
    if (best.axis >= 0 && !block_counts.empty()) {
      block_lefts.resize(blocks);
      for (std::uint32_t j = 0; j < blocks; ++j) {
        const std::uint32_t* c =
            &block_counts[(std::size_t{j} * 3 + static_cast<std::size_t>(best.axis)) * k_];
        block_lefts[j] = std::accumulate(c, c + best.plane, 0u);
      }
    }
    return best;
  }

  // find_split() for a node of at most small_node_threshold primitives, with the same result: a
  // small node has few non-empty bins, so instead of clearing and sweeping k bins per axis it
  // sorts its primitives by bin (stable insertion sort) and sweeps the groups of equal bins. A
  // group is a non-empty bin, so the candidates, their costs (the same unions and counts) and
  // the order of evaluation are those of find_split().
  Split find_split_small(const BuildPrim* src, std::uint32_t b, std::uint32_t e, const BinMap& map,
                         const float clo[4], const float chi[4]) const {
    Split best;
    const std::uint32_t n = e - b;
    V4 lo[small_node_threshold], hi[small_node_threshold];
    alignas(16) std::uint32_t bin[small_node_threshold][4];
    for (std::uint32_t i = 0; i < n; ++i) {
      lo[i] = xyz(load(src[b + i].lo));
      hi[i] = load(src[b + i].hi);
      map.bins_of(centroid(lo[i], hi[i]), bin[i]);
    }
    for (int a = 0; a < 3; ++a) {
      if (!(chi[a] > clo[a])) continue;
      std::uint32_t order[small_node_threshold];
      for (std::uint32_t i = 0; i < n; ++i) {
        std::uint32_t j = i;
        while (j > 0 && bin[order[j - 1]][a] > bin[i][a]) {
          order[j] = order[j - 1];
          --j;
        }
        order[j] = i;
      }
      // left_cost[j]: cost of the primitives order[0..j] when a group ends at j.
      float left_cost[small_node_threshold];
      V4 l = pos_inf(), h = neg_inf();
      for (std::uint32_t j = 0; j + 1 < n; ++j) {
        l = vmin(l, lo[order[j]]);
        h = vmax(h, hi[order[j]]);
        left_cost[j] = area(l, h) * static_cast<float>(j + 1);
      }
      l = pos_inf();
      h = neg_inf();
      for (std::uint32_t j = n; j-- > 1;) {
        l = vmin(l, lo[order[j]]);
        h = vmax(h, hi[order[j]]);
        const std::uint32_t plane = bin[order[j]][a];
        if (bin[order[j - 1]][a] == plane) continue;  // not the first of its group
        const std::uint32_t count = n - j;
        const float cost = left_cost[j - 1] + area(l, h) * static_cast<float>(count);
        if (cost < best.cost) {
          best.cost = cost;
          best.axis = a;
          best.plane = plane;
          best.left_count = j;
          best.right_lo = l;
          best.right_hi = h;
        }
      }
    }
    if (best.axis >= 0) {
      for (std::uint32_t i = 0; i < n; ++i) {
        if (bin[i][best.axis] < best.plane) {
          best.left_lo = vmin(best.left_lo, lo[i]);
          best.left_hi = vmax(best.left_hi, hi[i]);
        }
      }
    }
    return best;
  }

  // Stable partition of src[b, e) into dst[b, m) (bins below the plane) and dst[m, e), gathering
  // the centroid bounds of both sides. Large ranges: the binning's fixed blocks (`lefts`: their
  // left counts) get their two output offsets from prefix sums and scatter in parallel; the
  // output is exactly the sequential one.
  void partition(const BuildPrim* src, BuildPrim* dst, std::uint32_t b, std::uint32_t e, std::uint32_t m,
                 const Split& split, const Extent& x, const std::vector<std::uint32_t>& lefts, Extent& left,
                 Extent& right) const {
    const BinMap map(x, k_);
    const auto axis = static_cast<std::size_t>(split.axis);
    const std::uint32_t plane = split.plane;
    auto goes_left = [&](const BuildPrim& p, V4& c) {
      c = centroid(xyz(load(p.lo)), load(p.hi));
      alignas(16) std::uint32_t s[4];
      map.bins_of(c, s);
      return s[axis] < plane;
    };
    // Branch-free: the side only selects the store index and the bounds slot, so the order of
    // left and right primitives (which no predictor guesses) costs no mispredictions.
    auto scatter = [&](std::uint32_t lo, std::uint32_t hi, std::uint32_t l, std::uint32_t r, Extent& le,
                       Extent& re) {
      for (std::uint32_t i = lo; i < hi; ++i) {
        V4 c;
        if (goes_left(src[i], c)) {
          dst[l++] = src[i];
          le.add_centroid(c);
        } else {
          dst[r++] = src[i];
          re.add_centroid(c);
        }
      }
    };
    const std::uint32_t n = e - b;
    if (n < parallel_node_threshold) {
      scatter(b, e, b, m, left, right);
      return;
    }
    const std::uint32_t blocks = (n + block_size - 1) / block_size;
    std::vector<Extent> sides(2 * static_cast<std::size_t>(blocks));
    tbb::parallel_for(
        tbb::blocked_range<std::uint32_t>(0, blocks, 1),
        [&](const tbb::blocked_range<std::uint32_t>& r) {
          // Offsets of block j: the left and right primitives of all earlier blocks.
          std::uint32_t before = 0;
          for (std::uint32_t j = 0; j < r.begin(); ++j) before += lefts[j];
          for (std::uint32_t j = r.begin(); j < r.end(); ++j) {
            const std::uint32_t lo = b + j * block_size, hi = std::min(e, lo + block_size);
            const std::uint32_t rights_before = (lo - b) - before;
            scatter(lo, hi, b + before, m + rights_before, sides[2 * j], sides[2 * j + 1]);
            before += lefts[j];
          }
        },
        tbb::simple_partitioner());
    for (std::uint32_t j = 0; j < blocks; ++j) {
      left.add_extent(sides[2 * j]);
      right.add_extent(sides[2 * j + 1]);
    }
  }

  const BvhConfig& cfg_;
  std::uint32_t k_;
  BuildPrim* main_;
  BuildPrim* other_;
  BinnedSahBuild::SlotNode* slots_;
};

}  // namespace

BinnedSahBuild::BinnedSahBuild(std::span<const Aabb> boxes, const BvhConfig& config)
    : boxes_size_(boxes.size()) {
  const std::size_t n = boxes.size();
  if (n == 0) return;
  if (n > (std::size_t{1} << 31)) {
    throw SpatialBuildError("Bvh: " + std::to_string(n) +
                            " primitives exceed the builder's limit of 2^31 (node slots are 32-bit)");
  }
  prims_ = BuildArray<BuildPrim>(n);
  BuildArray<BuildPrim> other(n);
  slots_ = BuildArray<SlotNode>(2 * n - 1);
  BuildPrim* prims = prims_.data();
  auto fill = [&](std::uint32_t lo, std::uint32_t hi) {
    for (std::uint32_t i = lo; i < hi; ++i) {
      BuildPrim& p = prims[i];
      p.lo[0] = boxes[i].min.x;
      p.lo[1] = boxes[i].min.y;
      p.lo[2] = boxes[i].min.z;
      p.index = i;
      p.hi[0] = boxes[i].max.x;
      p.hi[1] = boxes[i].max.y;
      p.hi[2] = boxes[i].max.z;
      p.unused = 0;
    }
  };
  const auto count = static_cast<std::uint32_t>(n);
  tbb::parallel_for(tbb::blocked_range<std::uint32_t>(0, count, block_size),
                    [&](const tbb::blocked_range<std::uint32_t>& r) { fill(r.begin(), r.end()); });
  const Extent root = Builder::extent_of(prims, 0, count);
  Builder builder(config, prims, other.data(), slots_.data());
  node_count_ = builder.build(0, count, 0, 0, false, root);
}

}  // namespace cullkit::detail
