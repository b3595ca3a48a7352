// AVX2 build of the occlusion prefilter (occlusion_prefilter.hpp; body in
// occlusion_prefilter_lanes.hpp): the same float operations, eight lanes per instruction.
#include "occlusion_prefilter.hpp"

#include <algorithm>
#include <cmath>

namespace cullkit::detail {
namespace {
#include "occlusion_prefilter_lanes.hpp"
}  // namespace

std::uint32_t occlusion_prefilter_avx2(const glm::vec4* v, const OcclusionPrefilterParams& p) noexcept {
  return prefilter_lanes(v, p);
}

}  // namespace cullkit::detail
