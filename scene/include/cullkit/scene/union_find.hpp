#pragma once
// Union-find over 0..n-1 (topology of meshes, connected parts of occluders).
#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

namespace cullkit {

/// Disjoint sets of the elements 0..n-1 with path halving. The root of a set is always its
/// smallest element (unite() hangs the larger root under the smaller), so roots do not depend on
/// the order of the unions.
class DisjointSets {
 public:
  /// n singleton sets.
  explicit DisjointSets(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0u); }
  /// The root (smallest element) of x's set; x < n.
  [[nodiscard]] std::uint32_t find(std::uint32_t x) noexcept {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];
      x = parent_[x];
    }
    return x;
  }
  /// Merges the sets of a and b (a, b < n).
  void unite(std::uint32_t a, std::uint32_t b) noexcept {
    a = find(a);
    b = find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<std::uint32_t> parent_;
};

}  // namespace cullkit
