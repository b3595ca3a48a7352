#include <cullkit/scene/cpu_features.hpp>

namespace cullkit {

bool cpu_has_sse41() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  return __builtin_cpu_supports("sse4.1");
#else
  return false;
#endif
}

bool cpu_has_avx2() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  // __builtin_cpu_supports checks OS support (XGETBV) for AVX state as part of "avx2".
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
  return false;
#endif
}

bool cpu_has_avx512() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  // As for AVX2, the check includes the OS saving the AVX-512 state (XCR0 opmask and ZMM bits).
  return cpu_has_avx2() && __builtin_cpu_supports("avx512f");
#else
  return false;
#endif
}

}  // namespace cullkit
