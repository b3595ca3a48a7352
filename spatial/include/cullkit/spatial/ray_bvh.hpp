#pragma once
// Ray-oriented 4-wide BVH over triangles (the layout Embree traces), collapsed from a built
// binary SAH BVH: every node holds the boxes of up to four children in SoA form (one 4-wide
// float row per min/max and axis) so one SSE slab test classifies all four; leaves hold their
// triangles in SoA blocks of four (Triangle4) so the watertight edge test runs 4-wide. Children
// are visited near to far. prepare_triangles() builds it for a Bvh, so closest_triangle_hit()
// uses it transparently (triangle_rays.hpp). Design and measured rates: docs/rays.md.
//
// Results: the same as Bvh::closest_hit with TriangleIntersector. The 4-wide triangle test is
// bit-identical to intersect_triangle_sheared (same float operations per lane, no contraction
// in the SSE2 baseline; the double refinements are the same functions), and the 4-wide box test
// is bit-identical to detail::RayBoxTester. The visiting order differs and merged leaves skip
// the binary tree's innermost box tests, so: an exact tie (two triangles hit at the very same t:
// a shared edge or vertex, duplicate triangles) goes to the smaller triangle id here, whatever
// the order (the binary traversal keeps the last one it meets); and where the ray passes within
// rounding of a triangle's boundary, the binary tree's box test may drop a hit that the float
// edge test accepts here (a few per 10,000 grazing rays, t within the tolerance; every
// hit reported is one intersect_triangle_sheared reports at exactly that t).
//
// Batches: closest_hits()/any_hits() answer many rays exactly as the single-ray queries do,
// interleaving them on layouts larger than the caches (ray_batch.hpp; x2 rays/s on the
// 1M-triangle scene).
#include <cullkit/scene/triangle.hpp>
#include <cullkit/spatial/bvh.hpp>
#include <cullkit/spatial/detail/huge_page_allocator.hpp>
#include <cullkit/spatial/query.hpp>
#include <cullkit/spatial/ray_batch.hpp>
#include <cullkit/spatial/triangle_block.hpp>

#include <cstdint>
#include <span>
#include <vector>

namespace cullkit {

/// One node of a RayBvh (128 bytes, two cache lines): SoA boxes of four children and their
/// references. Unused child slots have an empty box (min +inf, max -inf) that no ray enters.
struct alignas(64) RayBvhNode {
  /// bounds[0..2][i]: min x, y, z of child i; bounds[3..5][i]: max x, y, z.
  float bounds[6][4];
  /// Child reference: node index (inner) or leaf_flag | first triangle block (leaf).
  std::uint32_t child[4];
  /// Number of triangles of a leaf child (0 for inner and unused children).
  std::uint32_t triangles[4];
  /// Set in child[i] when child i is a leaf.
  static constexpr std::uint32_t leaf_flag = 0x80000000u;
};

/// Build options of a RayBvh.
struct RayBvhConfig {
  /// A binary subtree with at most this many triangles becomes one leaf (1..64, up to 16
  /// blocks). 16 measured best on the 1M-triangle scene (docs/rays.md): traversal there is bound
  /// by node cache misses, and a leaf's blocks are contiguous, so fewer, larger leaves win.
  std::uint32_t max_leaf_triangles{16};
};

/// The wide BVH plus its triangles; read-only after build, so one instance serves any number of
/// threads. Queries allocate nothing (fixed stack on the caller's frame).
class RayBvh {
 public:
  /// Deepest traversal stack a query needs (3 pushes per level).
  static constexpr std::size_t stack_capacity = 256;

  /// Empty (every ray misses).
  RayBvh() = default;
  /// Collapses a binary BVH built over `mesh` (nodes in preorder, leaf_ids = triangle indices in
  /// leaf order, e.g. Bvh::nodes() and Bvh::leaf_ids()) into the 4-wide layout and gathers the
  /// triangles. A triangle index past the mesh or a vertex index past positions gives NaN vertices
  /// (never hit). Throws SpatialBuildError when the tree is too deep for stack_capacity.
  [[nodiscard]] static RayBvh build(std::span<const BvhNode> nodes, std::span<const PrimitiveId> leaf_ids,
                                    const TriangleMeshView& mesh, const RayBvhConfig& config = {});
  /// build() from any BasicBvh (all variants keep AABB nodes).
  template <class Volume>
  [[nodiscard]] static RayBvh build(const BasicBvh<Volume>& bvh, const TriangleMeshView& mesh,
                                    const RayBvhConfig& config = {}) {
    return build(bvh.nodes(), bvh.leaf_ids(), mesh, config);
  }

  /// Closest triangle hit in [ray.tmin, ray.tmax] (id = triangle index, t in units of
  /// |direction|); no hit for an untraceable ray (NaN/Inf, zero direction, tmin > tmax).
  [[nodiscard]] RayHit closest_hit(const Ray& ray) const noexcept;
  /// True when any triangle is hit in [ray.tmin, ray.tmax]; stops at the first hit found.
  [[nodiscard]] bool any_hit(const Ray& ray) const noexcept;
  /// closest_hit() of every ray into hits[i], scheduled by `mode` (interleaved: ray_stream_width
  /// rays in flight with their memory accesses overlapped). Identical results to closest_hit()
  /// in every mode; allocates nothing. False (nothing written) when hits.size() != rays.size().
  [[nodiscard]] bool closest_hits(std::span<const Ray> rays, std::span<RayHit> hits,
                                  RayBatchMode mode = RayBatchMode::automatic) const noexcept;
  /// any_hit() of every ray into occluded[i] (1 = hit, 0 = none), scheduled as closest_hits().
  /// False (nothing written) when occluded.size() != rays.size().
  [[nodiscard]] bool any_hits(std::span<const Ray> rays, std::span<std::uint8_t> occluded,
                              RayBatchMode mode = RayBatchMode::automatic) const noexcept;

  /// Number of wide nodes.
  [[nodiscard]] std::size_t node_count() const noexcept { return nodes_.size(); }
  /// Number of leaves.
  [[nodiscard]] std::size_t leaf_count() const noexcept { return leaves_; }
  /// Number of 4-triangle blocks (lanes include padding).
  [[nodiscard]] std::size_t block_count() const noexcept { return blocks_.size(); }
  /// Levels of wide nodes on the longest root-to-leaf path.
  [[nodiscard]] std::uint32_t depth() const noexcept { return depth_; }
  /// Bytes held (nodes and blocks).
  [[nodiscard]] std::size_t memory_bytes() const noexcept {
    return nodes_.size() * sizeof(RayBvhNode) + blocks_.size() * sizeof(TriangleBlock);
  }

 private:
  template <bool Any>
  class Trace;  // one ray's resumable traversal (ray_bvh.cpp)

  // Huge pages: rays read both arrays at random (detail/huge_page_allocator.hpp).
  std::vector<RayBvhNode, detail::HugePageAllocator<RayBvhNode>> nodes_;         // nodes_[0] is the root
  std::vector<TriangleBlock, detail::HugePageAllocator<TriangleBlock>> blocks_;  // leaf triangles, each leaf
                                                                                 // padded to whole blocks
  std::size_t leaves_{0};
  std::uint32_t depth_{0};
};

}  // namespace cullkit
