// AVX2 build of the span fill (occlusion_span_fill.hpp; body in occlusion_span_fill_kernel.hpp):
// the same float operations as the scalar reference, eight lanes per instruction; compiled with
// -mavx2, dispatched at run time.
#include "occlusion_span_fill.hpp"

#include <immintrin.h>

#include <algorithm>
#include <cstddef>

namespace cullkit::detail {
namespace {

#include "occlusion_lanes_avx2.hpp"
#include "occlusion_span_fill_kernel.hpp"

}  // namespace

OcclusionSpanFillResult occlusion_span_fill_avx2(const glm::vec4* v, int count,
                                                 const OcclusionSpanFillTarget& target) noexcept {
  return span_fill<V>(v, count, target);
}

}  // namespace cullkit::detail
