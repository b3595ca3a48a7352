#pragma once
// The checked box transform of the engine update path (Culler::set_world): the matrix's and the
// result's finiteness tested in the same pass as Arvo's transform (scene/src/aabb.cpp).
#include <cullkit/scene/aabb.hpp>

namespace cullkit {

/// transform(box, affine) into `out`, true when every matrix entry and the result are finite
/// (false for an empty box, a NaN or infinite entry, or a result that overflows float; `out` is
/// then unspecified). The result is bit-identical to transform()'s.
[[nodiscard]] bool transform_finite(const Aabb& box, const glm::mat4& affine, Aabb& out) noexcept;

}  // namespace cullkit
