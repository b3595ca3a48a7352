#pragma once
// Interleaved tracing of many independent rays on one thread, shared by the ray layouts
// (RayBvh, RayKdTree). A traversal that misses the caches waits ~100 ns per node or leaf it
// reads; with ray_stream_width rays in flight, each step of one ray requests (prefetches) what its next
// step reads and the other rays work meanwhile, so the misses overlap. This is memory-level
// parallelism only: every ray runs exactly the steps of its single-ray traversal, in the same
// order, so results are identical to tracing the rays one by one.
//
// A Trace is constructible from (tree, ray) and offers running() (false when the ray finished
// before any step), step() (one unit of work; false once finished) and result(). Lanes live on
// the caller's stack; nothing is allocated.
#include <cullkit/scene/ray.hpp>
#include <cullkit/spatial/ray_batch.hpp>

#include <cstddef>
#include <optional>
#include <span>

namespace cullkit::detail {

// Traces every ray of `rays` through `tree` with ray_stream_width lanes in flight; write(i,
// result) once per ray, in completion order.
template <class Trace, class Tree, class Write>
void trace_interleaved(const Tree& tree, std::span<const Ray> rays, Write&& write) noexcept {
  std::optional<Trace> lane[ray_stream_width];
  std::size_t ray_of[ray_stream_width] = {};
  std::size_t next = 0;
  // Starts, in lane l, the next ray that needs steps (rays finished at once are written here);
  // false when no ray is left.
  auto refill = [&](std::size_t l) {
    while (next < rays.size()) {
      const std::size_t i = next++;
      lane[l].emplace(tree, rays[i]);
      if (lane[l]->running()) {
        ray_of[l] = i;
        return true;
      }
      write(i, lane[l]->result());
    }
    lane[l].reset();
    return false;
  };
  std::size_t live = 0;
  for (std::size_t l = 0; l < ray_stream_width; ++l) live += refill(l) ? 1 : 0;
  while (live > 0) {
    for (std::size_t l = 0; l < ray_stream_width; ++l) {
      if (!lane[l] || lane[l]->step()) continue;
      write(ray_of[l], lane[l]->result());
      if (!refill(l)) --live;
    }
  }
}

}  // namespace cullkit::detail
