// SSE4.1 build of the span fill (occlusion_span_fill.hpp; body in occlusion_span_fill_kernel.hpp):
// each 8-lane value is a pair of 4-lane registers, the same float operations as the scalar
// reference; compiled with -msse4.1, dispatched at run time.
#include "occlusion_span_fill.hpp"

#include <smmintrin.h>

#include <algorithm>
#include <cstddef>

namespace cullkit::detail {
namespace {

#include "occlusion_lanes_sse41.hpp"
#include "occlusion_span_fill_kernel.hpp"

}  // namespace

OcclusionSpanFillResult occlusion_span_fill_sse41(const glm::vec4* v, int count,
                                                  const OcclusionSpanFillTarget& target) noexcept {
  return span_fill<V>(v, count, target);
}

}  // namespace cullkit::detail
