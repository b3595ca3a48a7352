#pragma once
// Fixed-capacity stack on the caller's stack frame: traversal never allocates. Capacity is a
// compile-time bound derived from the index's maximum depth; push past it is a logic error
// (checked by assert in debug builds; builders guarantee the bound).
#include <array>
#include <cassert>
#include <cstddef>

namespace cullkit::detail {

/// LIFO of at most N items.
template <class T, std::size_t N>
class InlineStack {
 public:
  void push(const T& v) noexcept {
    assert(size_ < N);
    items_[size_++] = v;
  }
  [[nodiscard]] T pop() noexcept { return items_[--size_]; }
  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }

 private:
  std::array<T, N> items_;
  std::size_t size_{0};
};

}  // namespace cullkit::detail
