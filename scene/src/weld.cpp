// weld_points(), weld_corners(): one sort of the points by an integer key per coordinate whose
// order is the order of the float values, so welded ids come out in value order (the convexity
// test numbers its integer points that way) and NaNs cannot break the sort.
#include <cullkit/scene/weld.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <compare>
#include <limits>

namespace cullkit {
namespace {

// Monotone in the value for non-NaN floats (-0 folded onto +0): negative floats have their bits
// flipped (larger magnitude, smaller key), non-negative ones get the sign bit set.
std::uint32_t order_key(float v) noexcept {
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(v == 0.0f ? 0.0f : v);
  return (bits & 0x80000000u) != 0 ? ~bits : bits | 0x80000000u;
}

struct KeyedPoint {
  std::array<std::uint32_t, 3> key;
  std::uint32_t point;  // ties broken by the point's number, so first[] is the smallest
  auto operator<=>(const KeyedPoint&) const = default;
};

template <class PointAt>
bool weld(std::size_t n, PointAt point_at, std::vector<std::uint32_t>& ids,
          std::vector<std::uint32_t>& first) {
  ids.clear();
  first.clear();
  if (n > std::numeric_limits<std::uint32_t>::max()) return false;
  std::vector<KeyedPoint> keyed(n);
  for (std::size_t k = 0; k < n; ++k) {
    const glm::vec3& p = point_at(k);
    keyed[k] = {{order_key(p.x), order_key(p.y), order_key(p.z)}, static_cast<std::uint32_t>(k)};
  }
  std::sort(keyed.begin(), keyed.end());
  ids.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (i == 0 || keyed[i].key != keyed[i - 1].key) first.push_back(keyed[i].point);
    ids[keyed[i].point] = static_cast<std::uint32_t>(first.size() - 1);
  }
  return true;
}

}  // namespace

bool weld_points(std::span<const glm::vec3> positions, std::vector<std::uint32_t>& ids,
                 std::vector<std::uint32_t>& first) {
  return weld(
      positions.size(), [&](std::size_t k) -> const glm::vec3& { return positions[k]; }, ids, first);
}

bool weld_corners(std::span<const glm::vec3> positions, std::span<const std::uint32_t> indices,
                  std::vector<std::uint32_t>& ids, std::vector<std::uint32_t>& first) {
  for (const std::uint32_t i : indices) {
    if (i >= positions.size()) {
      ids.clear();
      first.clear();
      return false;
    }
  }
  return weld(
      indices.size(), [&](std::size_t k) -> const glm::vec3& { return positions[indices[k]]; }, ids, first);
}

}  // namespace cullkit
