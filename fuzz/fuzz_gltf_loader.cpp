// libFuzzer target: arbitrary bytes into load_gltf_from_memory() (JSON documents, and GLB
// containers when the bytes start with the magic). Every input must either load or throw
// LoadError; anything else (a crash, a sanitizer report, another exception, a leak, a timeout or
// unbounded memory) is a finding.
#include "fuzz_scene_checks.hpp"

#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/load_error.hpp>

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    // No base directory: relative URIs resolve nowhere useful, so loads stay in memory.
    cullkit::fuzz::check_scene(cullkit::load_gltf_from_memory(data, size, "/nonexistent-cullkit-fuzz",
                                                              "fuzz.gltf", cullkit::fuzz::fuzz_options()));
  } catch (const cullkit::LoadError&) {
    // Refused with a message: the expected outcome for malformed input.
  }
  return 0;
}
