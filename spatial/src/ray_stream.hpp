#pragma once
// Interleaved tracing of many independent rays on one thread, shared by the ray layouts
// (RayBvh, RayKdTree). A traversal that misses the caches waits ~100 ns per node or leaf it
// reads. With ray_stream_width rays in flight, each step of one ray requests (prefetches) what
// its next step reads and the other rays work meanwhile, so the misses overlap. This is
// memory-level parallelism only: every ray runs exactly the steps of its single-ray traversal,
// in the same order, so results are identical to tracing the rays one by one.
//
// A Trace is constructible from (tree, ray) and offers running() (false when the ray finished
// before any step), step() (one unit of work; false once finished), run() (to completion, the
// single-ray form) and result(). Lanes live on the caller's stack; nothing is allocated. The
// batch entry points below serve both layouts' closest_hits()/any_hits().
#include <cullkit/scene/ray.hpp>
#include <cullkit/spatial/query.hpp>
#include <cullkit/spatial/ray_batch.hpp>
#include <cullkit/spatial/triangle_intersector.hpp>  // CULLKIT_ALWAYS_INLINE

#include <cstddef>
#include <cstdint>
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

// One ray traced to completion with Trace (its single-ray form: run()).
template <class Trace, class Tree>
CULLKIT_ALWAYS_INLINE RayHit trace_one(const Tree& tree, const Ray& ray) noexcept {
  Trace trace(tree, ray);
  if (trace.running()) trace.run();
  return trace.result();
}

// Every ray of `rays` through `tree` as `mode` schedules it; write(i, result) once per ray.
template <class Trace, class Tree, class Write>
void trace_batch(const Tree& tree, std::span<const Ray> rays, RayBatchMode mode, Write&& write) noexcept {
  if (batch_interleaves(mode, tree.memory_bytes())) {
    trace_interleaved<Trace>(tree, rays, write);
  } else {
    for (std::size_t i = 0; i < rays.size(); ++i) write(i, trace_one<Trace>(tree, rays[i]));
  }
}

// The layouts' closest_hits(): ClosestTrace's result per ray into hits.
template <class ClosestTrace, class Tree>
bool batch_closest_hits(const Tree& tree, std::span<const Ray> rays, std::span<RayHit> hits,
                        RayBatchMode mode) noexcept {
  if (hits.size() != rays.size()) return false;
  trace_batch<ClosestTrace>(tree, rays, mode, [&](std::size_t i, RayHit h) { hits[i] = h; });
  return true;
}

// The layouts' any_hits(): 1 where AnyTrace found a hit, else 0.
template <class AnyTrace, class Tree>
bool batch_any_hits(const Tree& tree, std::span<const Ray> rays, std::span<std::uint8_t> occluded,
                    RayBatchMode mode) noexcept {
  if (occluded.size() != rays.size()) return false;
  trace_batch<AnyTrace>(tree, rays, mode, [&](std::size_t i, RayHit h) { occluded[i] = h.hit() ? 1 : 0; });
  return true;
}

}  // namespace cullkit::detail
