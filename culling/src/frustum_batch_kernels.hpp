#pragma once
// Internal: the AVX2 batch kernels (frustum_batch_avx2.cpp, compiled with -mavx2) and the scalar
// per-element tests they share with the dispatcher (frustum_batch.cpp, compiled without -mfma so
// the tails give the scalar reference bits).
#include <cullkit/culling/frustum_batch.hpp>

#include <cstddef>
#include <cstdint>

namespace cullkit::detail {

/// Scalar reference test of box i (the AVX2 kernels' tail).
Containment classify_box_scalar(const PlaneSet& ps, const AabbSoaView& b, std::size_t i) noexcept;
/// Scalar reference test of sphere i (the AVX2 kernels' tail).
Containment classify_sphere_scalar(const PlaneSet& ps, const SphereSoaView& s, std::size_t i) noexcept;

/// AVX2 box kernel over [begin, end); call only when cpu_has_avx2().
void classify_aabbs_avx2(const PlaneSet& planes, const AabbSoaView& boxes, std::size_t begin, std::size_t end,
                         Containment* out) noexcept;
/// AVX2 sphere kernel over [begin, end); call only when cpu_has_avx2().
void classify_spheres_avx2(const PlaneSet& planes, const SphereSoaView& s, std::size_t begin, std::size_t end,
                           Containment* out) noexcept;
/// AVX2 gathered-index box kernel; every id must be < boxes.size().
void classify_aabbs_indexed_avx2(const PlaneSet& planes, const AabbSoaView& boxes, const std::uint32_t* ids,
                                 std::size_t n, Containment* out) noexcept;

}  // namespace cullkit::detail
