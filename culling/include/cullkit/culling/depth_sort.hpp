#pragma once
// Front-to-back order of many items by a non-negative depth key, ties broken by id: the order of
// std::sort with that comparator, in O(n) plus short sorts. Used by the occlusion stage, whose
// 100k+ occludees a frame made the comparison sort its largest cost after projection.
//
// Contract: keys are +0, positive floats or +inf (never NaN or negative: their bit patterns would
// not order like the values). For non-negative IEEE floats the 32-bit pattern is monotonic in the
// value, so one counting pass over the top bits of (bits - min bits) puts the items in buckets
// that are already in order; each bucket is then sorted by (key, id). Allocates nothing.
#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>

namespace cullkit {

/// Bucket counters depth_sort() can use (its `buckets` span needs at most this plus one).
inline constexpr std::size_t depth_sort_max_buckets = 65536;

/// Sorts `items` by (key(item), id(item)) ascending. `buffer` (same size as items) and `buckets`
/// (depth_sort_max_buckets + 1 counters) are caller scratch. Returns the span holding the
/// sorted items: `items` for small inputs (sorted in place), else `buffer`.
template <class T, class Key, class Id>
[[nodiscard]] std::span<T> depth_sort(std::span<T> items, std::span<T> buffer,
                                      std::span<std::uint32_t> buckets, Key&& key, Id&& id) {
  auto less = [&](const T& a, const T& b) {
    const float ka = key(a), kb = key(b);
    return ka < kb || (ka == kb && id(a) < id(b));
  };
  const std::size_t n = items.size();
  if (n < 4096 || buffer.size() < n || buckets.size() < 2) {
    std::sort(items.begin(), items.end(), less);
    return items;
  }
  std::uint32_t lo = std::numeric_limits<std::uint32_t>::max(), hi = 0;
  for (const T& t : items) {
    const auto bits = std::bit_cast<std::uint32_t>(key(t));
    lo = std::min(lo, bits);
    hi = std::max(hi, bits);
  }
  // A power-of-two bucket count near n / 8, and the shift mapping the key bit range onto it.
  const std::size_t max_buckets = std::min(depth_sort_max_buckets, buckets.size() - 1);
  const int bucket_bits =
      std::min(static_cast<int>(std::bit_width(n / 8)), static_cast<int>(std::bit_width(max_buckets))) - 1;
  const int shift = std::max(0, static_cast<int>(std::bit_width(hi - lo)) - bucket_bits);
  const std::size_t count = std::size_t{1} << bucket_bits;
  auto bucket = [&](const T& t) {
    return static_cast<std::size_t>((std::bit_cast<std::uint32_t>(key(t)) - lo) >> shift);
  };
  std::fill(buckets.begin(), buckets.begin() + static_cast<std::ptrdiff_t>(count + 1), 0u);
  for (const T& t : items) ++buckets[bucket(t) + 1];
  for (std::size_t k = 1; k <= count; ++k) buckets[k] += buckets[k - 1];
  for (const T& t : items) buffer[buckets[bucket(t)]++] = t;
  // buckets[k] is now the end of bucket k.
  std::size_t begin = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t end = buckets[k];
    if (end - begin > 1) {
      std::sort(buffer.begin() + static_cast<std::ptrdiff_t>(begin),
                buffer.begin() + static_cast<std::ptrdiff_t>(end), less);
    }
    begin = end;
  }
  return buffer.first(n);
}

}  // namespace cullkit
