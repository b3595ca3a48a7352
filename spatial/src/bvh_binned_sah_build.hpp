// Binned-SAH BVH construction (private to spatial/src; bvh_binned_sah_build.cpp has the
// algorithm and its references). BasicBvh::build_from runs it over the primitive boxes, then
// reads the tree in preorder and the primitives in leaf order.
#pragma once
#include <cullkit/spatial/bvh.hpp>
#include <cullkit/spatial/detail/huge_page_allocator.hpp>

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace cullkit::detail {

/// A primitive reference in the builder: its box and build-input index, 32 bytes and 16-aligned
/// so that the lower and upper corners load as two 4-float registers (w = index / unused).
struct alignas(16) BuildPrim {
  float lo[3];           ///< Box minimum.
  std::uint32_t index;   ///< Build-input index of the primitive.
  float hi[3];           ///< Box maximum.
  std::uint32_t unused;  ///< Padding (keeps hi 16-aligned).
};

/// Uninitialised array on huge pages: the builder's scratch is written before it is read, so
/// zero-filling it (std::vector::resize) would only add a pass over memory.
template <class T>
class BuildArray {
 public:
  /// Empty array.
  BuildArray() = default;
  /// n uninitialised elements.
  explicit BuildArray(std::size_t n)
      : data_(n == 0 ? nullptr : HugePageAllocator<T>().allocate(n)), size_(n) {}
  BuildArray(const BuildArray&) = delete;
  BuildArray& operator=(const BuildArray&) = delete;
  /// Takes o's storage.
  BuildArray(BuildArray&& o) noexcept : data_(o.data_), size_(o.size_) {
    o.data_ = nullptr;
    o.size_ = 0;
  }
  /// Frees this storage and takes o's.
  BuildArray& operator=(BuildArray&& o) noexcept {
    if (this != &o) {
      if (data_ != nullptr) HugePageAllocator<T>().deallocate(data_, size_);
      data_ = o.data_;
      size_ = o.size_;
      o.data_ = nullptr;
      o.size_ = 0;
    }
    return *this;
  }
  ~BuildArray() {
    if (data_ != nullptr) HugePageAllocator<T>().deallocate(data_, size_);
  }
  /// Element i.
  [[nodiscard]] T& operator[](std::size_t i) noexcept { return data_[i]; }
  /// Element i.
  [[nodiscard]] const T& operator[](std::size_t i) const noexcept { return data_[i]; }
  /// First element.
  [[nodiscard]] T* data() noexcept { return data_; }
  /// First element.
  [[nodiscard]] const T* data() const noexcept { return data_; }
  /// Number of elements.
  [[nodiscard]] std::size_t size() const noexcept { return size_; }

 private:
  T* data_{nullptr};
  std::size_t size_{0};
};

/// Builds a binned-SAH tree over boxes; the tree is then read with for_each_preorder() and
/// the primitives in leaf order with leaf_prims(). Deterministic for any TBB thread count.
class BinnedSahBuild {
 public:
  /// Builds over `boxes` (validated by the caller: finite, min <= max) with the costs, bins,
  /// leaf size and depth limit of `config`. Throws SpatialBuildError for more than 2^31 boxes
  /// (node slots are 32-bit).
  BinnedSahBuild(std::span<const Aabb> boxes, const BvhConfig& config);

  /// Number of nodes of the tree (0 for no boxes).
  [[nodiscard]] std::uint32_t node_count() const noexcept { return node_count_; }
  /// Primitives in leaf order (leaf slot s holds leaf_prims()[s]).
  [[nodiscard]] std::span<const BuildPrim> leaf_prims() const noexcept {
    return {prims_.data(), boxes_size_};
  }
  /// Calls f(index, node, begin, end, parent, right_of) for every node in depth-first preorder,
  /// with [begin, end) the node's leaf-slot range, parent its parent's index (0xffffffff for the
  /// root) and right_of the index of the node whose right child it is (else 0xffffffff): an inner
  /// node's `first` is 0 until its right child is visited, which must patch it.
  template <class F>
  void for_each_preorder(F&& f) const;

  /// A node in its range-derived slot (see the .cpp): count > 0 leaf, else right = slot of
  /// the right child (the left child is slot + 1).
  struct SlotNode {
    float lo[3];          ///< Box minimum.
    std::uint32_t count;  ///< Primitives (leaf) or 0 (inner).
    float hi[3];          ///< Box maximum.
    std::uint32_t right;  ///< Slot of the right child (inner).
  };

 private:
  std::size_t boxes_size_{0};
  std::uint32_t node_count_{0};
  BuildArray<BuildPrim> prims_;  // leaf order once built
  BuildArray<SlotNode> slots_;   // 2n - 1 slots, only node_count_ of them written
};

template <class F>
void BinnedSahBuild::for_each_preorder(F&& f) const {
  if (boxes_size_ == 0) return;
  struct Item {
    std::uint32_t slot, begin, end, parent, patch;
  };
  constexpr std::uint32_t none = 0xffffffffu;
  // Depth-first with an explicit stack: the tree is at most depth_limit deep, so the stack holds
  // at most one pending right child per level.
  Item stack[BasicBvh<Aabb>::depth_limit + 2];
  std::size_t top = 0;
  stack[top++] = {0u, 0u, static_cast<std::uint32_t>(boxes_size_), none, none};
  std::uint32_t index = 0;
  while (top > 0) {
    const Item it = stack[--top];
    const SlotNode& s = slots_[it.slot];
    BvhNode node;
    node.box.min = glm::vec3(s.lo[0], s.lo[1], s.lo[2]);
    node.box.max = glm::vec3(s.hi[0], s.hi[1], s.hi[2]);
    node.first = s.count > 0 ? it.begin : 0u;
    node.count = s.count;
    f(index, node, it.begin, it.end, it.parent, it.patch);
    if (s.count == 0) {
      // Slots: the left child of the node over [b, e) at slot i is at i + 1 and the right child
      // over [m, e) at i + 2 (m - b), so m follows from the right child's slot.
      const std::uint32_t mid = it.begin + (s.right - it.slot) / 2;
      stack[top++] = {s.right, mid, it.end, index, index};
      stack[top++] = {it.slot + 1, it.begin, mid, index, none};
    }
    ++index;
  }
}

}  // namespace cullkit::detail
