// Scalar reference build of the span fill (occlusion_span_fill.hpp): the eight lanes are plain
// loops, each operation the IEEE float one with x86 min / max semantics, so the SIMD builds
// match it bit for bit.
#include "occlusion_span_fill.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace cullkit::detail {
namespace {

#include "occlusion_lanes_scalar.hpp"
#include "occlusion_span_fill_kernel.hpp"

}  // namespace

OcclusionSpanFillResult occlusion_span_fill_scalar(const glm::vec4* v, int count,
                                                   const OcclusionSpanFillTarget& target) noexcept {
  return span_fill<V>(v, count, target);
}

}  // namespace cullkit::detail
