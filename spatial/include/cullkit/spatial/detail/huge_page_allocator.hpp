#pragma once
// Allocator for the big read-mostly arrays that rays visit at random (triangle blocks, nodes):
// allocations of 1 MiB and more are rounded up to whole 2 MiB pages, 2 MiB-aligned and, on Linux,
// marked MADV_HUGEPAGE so transparent huge pages back them (from 1 MiB: the RayKdTree's nodes,
// 1.8 MB on the 1M-triangle scene, traced 3-4% faster on huge pages; at most half of such an
// allocation is rounding). Random reads over a 100 MB array otherwise miss the TLB on
// almost every block (26k 4-KiB pages against a few thousand TLB entries); with 2 MiB pages the
// whole array needs 50 entries. Smaller allocations use operator new, aligned to a cache line (so
// layouts that pack nodes per line stay aligned). Where the kernel refuses huge pages, the memory
// is ordinary memory: only speed changes.
#include <cstddef>
#include <cstdlib>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace cullkit::detail {

/// std::allocator replacement that backs large arrays with transparent huge pages (see above).
template <class T>
struct HugePageAllocator {
  using value_type = T;  ///< Element type.
  /// Huge page size (bytes).
  static constexpr std::size_t huge_page = std::size_t{2} << 20;
  /// Size from which allocations are huge-page aligned and advised (bytes).
  static constexpr std::size_t huge_threshold = huge_page / 2;
  /// Alignment of smaller allocations (a cache line, or more when T needs it).
  static constexpr std::size_t line_alignment = alignof(T) > 64 ? alignof(T) : 64;

  HugePageAllocator() noexcept = default;
  /// Rebinding copy.
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) noexcept {}

  /// Storage for n objects; throws std::bad_alloc.
  [[nodiscard]] T* allocate(std::size_t n) {
    if (n > static_cast<std::size_t>(-1) / sizeof(T)) throw std::bad_alloc();
    const std::size_t bytes = n * sizeof(T);
    if (bytes < huge_threshold)
      return static_cast<T*>(::operator new (bytes, std::align_val_t{line_alignment}));
    const std::size_t rounded = (bytes + huge_page - 1) / huge_page * huge_page;
    void* p = std::aligned_alloc(huge_page, rounded);
    if (p == nullptr) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    (void)madvise(p, rounded, MADV_HUGEPAGE);  // advice only: failure leaves ordinary pages
#endif
    return static_cast<T*>(p);
  }
  /// Frees storage from allocate(n).
  void deallocate(T* p, std::size_t n) noexcept {
    if (n * sizeof(T) < huge_threshold) {
      ::operator delete (p, std::align_val_t{line_alignment});
    } else {
      std::free(p);
    }
  }
  /// All instances are interchangeable.
  template <class U>
  bool operator==(const HugePageAllocator<U>&) const noexcept {
    return true;
  }
};

}  // namespace cullkit::detail
