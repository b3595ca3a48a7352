#pragma once
// Run-time CPU feature detection for SIMD dispatch (the default build targets baseline x86-64).

namespace cullkit {

/// True when the CPU supports SSE4.1.
[[nodiscard]] bool cpu_has_sse41() noexcept;
/// True when the CPU supports AVX2 and FMA (and the OS saves YMM state).
[[nodiscard]] bool cpu_has_avx2() noexcept;
/// True when the CPU and OS support AVX-512F (and AVX2 with FMA, which every such CPU has).
[[nodiscard]] bool cpu_has_avx512() noexcept;

}  // namespace cullkit
