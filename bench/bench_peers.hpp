#pragma once
// The peers the Moc benchmarks compare against (docs/peers.md): Intel's Masked Occlusion
// Culling, built from the shared data folder by cmake/CullkitPeers.cmake when it is present
// (CULLKIT_HAVE_MOC).
#include <memory>

#if defined(CULLKIT_HAVE_MOC)
#include <MaskedOcclusionCulling.h>
#endif

namespace cullkit::bench {

/// SkipWithError text when the peer was not found at configure time.
inline constexpr const char* moc_absent_message =
    "Masked Occlusion Culling peer absent at configure time (set CULLKIT_DATA or place it at "
    "../shared/peers/MaskedOcclusionCulling, then re-run cmake)";

#if defined(CULLKIT_HAVE_MOC)
/// MOC objects are made by Create() and must be freed by Destroy(), never delete.
struct MocDestroy {
  void operator()(MaskedOcclusionCulling* moc) const noexcept { MaskedOcclusionCulling::Destroy(moc); }
};
using MocPtr = std::unique_ptr<MaskedOcclusionCulling, MocDestroy>;

/// MOC's AVX2 implementation (Create falls back to the best the CPU has when AVX2 is missing).
inline MocPtr make_moc_avx2() {
  return MocPtr(MaskedOcclusionCulling::Create(MaskedOcclusionCulling::AVX2));
}

/// Name of the implementation MOC picked, for labels.
inline const char* moc_implementation_name(MaskedOcclusionCulling& moc) {
  switch (moc.GetImplementation()) {
    case MaskedOcclusionCulling::SSE2:
      return "SSE2";
    case MaskedOcclusionCulling::SSE41:
      return "SSE4.1";
    case MaskedOcclusionCulling::AVX2:
      return "AVX2";
    case MaskedOcclusionCulling::AVX512:
      return "AVX-512";
  }
  return "?";
}
#endif

}  // namespace cullkit::bench
