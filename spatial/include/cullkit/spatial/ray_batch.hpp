#pragma once
// Scheduling of the batch ray queries of the ray layouts (RayBvh::closest_hits,
// RayKdTree::closest_hits and their any_hits). Results never depend on it.
#include <cstddef>
#include <cstdint>

namespace cullkit {

/// How a batch ray query schedules its rays on the calling thread.
enum class RayBatchMode : std::uint8_t {
  automatic,    ///< interleaved when the layout is at least ray_interleave_min_bytes, else sequential
  sequential,   ///< one ray after another (best while the layout fits the caches)
  interleaved,  ///< ray_stream_width rays in flight, each prefetching what its next step reads
};

/// Rays in flight in an interleaved batch: while one waits for memory, the others work (12-16
/// measured best on the 1M-triangle scene; 24 and more lose to the CPU's miss-buffer limit).
inline constexpr std::size_t ray_stream_width = 16;

/// Layout size from which RayBatchMode::automatic interleaves: a smaller layout stays in the
/// caches, where interleaving only costs (KD layout: x0.78 at 5 MB, x1.1 at 27 MB, x1.2-1.3 at
/// 85 MB, measured on a 2-core EPYC).
inline constexpr std::size_t ray_interleave_min_bytes = std::size_t{16} << 20;

/// True when a batch in `mode` over a ray layout of `layout_bytes` (memory_bytes()) is traced
/// interleaved.
[[nodiscard]] constexpr bool batch_interleaves(RayBatchMode mode, std::size_t layout_bytes) noexcept {
  return mode == RayBatchMode::interleaved ||
         (mode == RayBatchMode::automatic && layout_bytes >= ray_interleave_min_bytes);
}

}  // namespace cullkit
