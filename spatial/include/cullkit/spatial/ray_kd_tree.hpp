#pragma once
// Ray-oriented copy of a built KdTree over triangles: the same nodes and splits, but every leaf
// (and every inner node with resident triangles) holds its triangles' vertices in SoA blocks of
// four (TriangleBlock) in tree order, so a leaf is one contiguous read and the watertight edge
// test runs 4-wide (the kernel the RayBvh uses). prepare_triangles() builds it for a KdTree, so
// closest_triangle_hit() uses it transparently (triangle_rays.hpp). Design, memory and measured
// rates: docs/rays.md.
//
// Results: the KdTree's closest hit with TriangleIntersector, with the same traversal (cells front
// to back, early exit once the best hit lies in the current cell): every hit reported is one
// intersect_triangle_sheared reports at exactly that t (the 4-wide test is bit-identical per
// lane), and an exact tie (two triangles at the very same t) goes to the smaller triangle id.
//
// Batches: closest_hits()/any_hits() answer many rays exactly as the single-ray queries do,
// interleaving them on layouts larger than the caches (ray_batch.hpp; x1.1-1.3 rays/s on the
// 1M-triangle scene).
//
// Memory: a triangle referenced by r leaves is stored r times, and each leaf is padded to whole
// blocks (160 bytes per block with the ids), so this costs more than the KdTree's 4-byte
// references; memory_bytes() reports it.
#include <cullkit/spatial/detail/huge_page_allocator.hpp>
#include <cullkit/spatial/detail/ray_box.hpp>
#include <cullkit/spatial/kd_tree.hpp>
#include <cullkit/spatial/query.hpp>
#include <cullkit/spatial/ray_batch.hpp>
#include <cullkit/spatial/triangle_block.hpp>

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace cullkit {

/// A child of a RayKdTree node: an inner node index, or leaf_flag | first triangle block, or
/// `empty` (a leaf without triangles: never visited).
using RayKdRef = std::uint32_t;

/// One inner node of a RayKdTree (16 bytes, four per cache line): split plane, both children, and
/// the triangle count of each leaf child, so reaching a leaf costs no node read and an empty leaf
/// costs nothing.
struct alignas(16) RayKdNode {
  /// Set in a child reference that is a leaf (the rest is its first triangle block).
  static constexpr RayKdRef leaf_flag = 0x80000000u;
  /// Child reference of a leaf without triangles.
  static constexpr RayKdRef empty = 0xffffffffu;
  /// Leaf triangle count stored in bits; larger leaves store this and keep their count in
  /// RayKdTree::large_leaves().
  static constexpr std::uint32_t count_overflow = (1u << 14) - 1u;

  float split{0.0f};                ///< Split coordinate.
  std::uint32_t bits{0};            ///< axis in bits 0..1, resident flag in bit 2, the two leaf
                                    ///< children's triangle counts in bits 3..16 and 17..30.
  RayKdRef child[2]{empty, empty};  ///< Children below (0) and above (1) the split.

  /// Split axis (0, 1, 2).
  [[nodiscard]] std::uint32_t axis() const noexcept { return bits & 3u; }
  /// True when triangles are resident at this node (tested before either child).
  [[nodiscard]] bool has_resident() const noexcept { return (bits & 4u) != 0; }
  /// Stored triangle count of leaf child i (count_overflow: look it up in large_leaves()).
  [[nodiscard]] std::uint32_t leaf_count(int i) const noexcept {
    return (bits >> (3 + 14 * i)) & count_overflow;
  }
};

/// Triangles resident at one inner node of a RayKdTree, or the triangles of a leaf too large for
/// the node's count bits.
struct RayKdRun {
  std::uint32_t key;          ///< Inner node index (resident()) or first block (large_leaves()).
  std::uint32_t first_block;  ///< First triangle block.
  std::uint32_t triangles;    ///< Number of triangles.
};

/// The KD-tree's nodes plus leaf-ordered triangle blocks; read-only after build, so one instance
/// serves any number of threads. Queries allocate nothing (fixed stack on the caller's frame).
class RayKdTree {
 public:
  /// Empty (every ray misses).
  RayKdTree() = default;
  /// Copies `tree` (built over `mesh` with KdTree::build(mesh, ...): ids are triangle indices)
  /// and gathers its leaves' and resident triangles into blocks. A triangle index past the mesh
  /// or a vertex index past positions gives NaN vertices (never hit). Throws SpatialBuildError
  /// when the tree needs more than 2^31 nodes or triangle blocks.
  [[nodiscard]] static RayKdTree build(const KdTree& tree, const TriangleMeshView& mesh);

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
  /// any_hit() of every ray into occluded[i] (1 = hit, 0 = none), interleaved as closest_hits().
  /// False (nothing written) when occluded.size() != rays.size().
  [[nodiscard]] bool any_hits(std::span<const Ray> rays, std::span<std::uint8_t> occluded,
                              RayBatchMode mode = RayBatchMode::automatic) const noexcept;

  /// Inner nodes in the KdTree's preorder (leaves live in their parents' child references).
  [[nodiscard]] std::span<const RayKdNode> nodes() const noexcept { return nodes_; }
  /// The root: an inner node index, or a leaf reference (a tree of one leaf), or RayKdNode::empty.
  [[nodiscard]] RayKdRef root() const noexcept { return root_; }
  /// Inner nodes with resident triangles, sorted by node index.
  [[nodiscard]] std::span<const RayKdRun> resident() const noexcept { return resident_; }
  /// Leaves with at least RayKdNode::count_overflow triangles, sorted by first block.
  [[nodiscard]] std::span<const RayKdRun> large_leaves() const noexcept { return large_leaves_; }
  /// Number of 4-triangle blocks (lanes include padding).
  [[nodiscard]] std::size_t block_count() const noexcept { return blocks_.size(); }
  /// Bytes held (nodes, blocks, resident and large-leaf tables).
  [[nodiscard]] std::size_t memory_bytes() const noexcept {
    return nodes_.size() * sizeof(RayKdNode) + blocks_.size() * sizeof(TriangleBlock) +
           (resident_.size() + large_leaves_.size()) * sizeof(RayKdRun);
  }

 private:
  template <bool Any>
  class Trace;  // one ray's resumable traversal (ray_kd_tree.cpp)
  // Triangle count of the leaf with first block `ref` whose stored count is `stored`.
  [[nodiscard]] std::uint32_t leaf_triangles(RayKdRef ref, std::uint32_t stored) const noexcept;

  std::vector<RayKdNode, detail::HugePageAllocator<RayKdNode>> nodes_;
  std::vector<RayKdRun> resident_;      // sorted by node
  std::vector<RayKdRun> large_leaves_;  // sorted by first block
  RayKdRef root_{RayKdNode::empty};
  std::uint32_t root_count_{0};  // triangles of a root leaf
  std::vector<TriangleBlock, detail::HugePageAllocator<TriangleBlock>>
      blocks_;  // leaf and resident triangles, each run padded to whole blocks
  Aabb root_box_;
};

}  // namespace cullkit
