#pragma once
// Caller-owned, per-thread scratch for queries on indices that store a primitive in several
// leaves (KD-tree, BSP): a mailbox so each primitive is reported once. Indices that store each
// primitive once (BVH, loose trees) ignore it. Grows on first use (warm-up), never afterwards.
#include <cstdint>
#include <vector>

namespace cullkit {

/// Mailbox for duplicate suppression; one per thread, reused across queries and indices.
class QueryScratch {
 public:
  /// Starts a query over `primitive_count` primitives (allocates only when it grows).
  void begin(std::size_t primitive_count) {
    if (stamps_.size() < primitive_count) stamps_.resize(primitive_count, 0u);
    if (++epoch_ == 0u) {  // wrapped: old stamps could collide, clear once every 2^32 queries
      std::fill(stamps_.begin(), stamps_.end(), 0u);
      epoch_ = 1u;
    }
  }
  /// True the first time primitive `index` (internal index < primitive_count) is seen in this query.
  [[nodiscard]] bool first_visit(std::uint32_t index) noexcept {
    if (stamps_[index] == epoch_) return false;
    stamps_[index] = epoch_;
    return true;
  }
  /// Heap bytes held (the stamps' capacity).
  [[nodiscard]] std::size_t capacity_bytes() const noexcept { return stamps_.capacity() * sizeof(std::uint32_t); }

 private:
  std::vector<std::uint32_t> stamps_;
  std::uint32_t epoch_{0};
};

}  // namespace cullkit
