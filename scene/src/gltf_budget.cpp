// The loader's memory budget (docs/gltf.md, "Safe loading"): a file may make the loader allocate
// at most min(max_memory_bytes, memory_factor * input bytes + memory_allowance), where the input
// bytes are the file plus the external buffers it names. Every allocation whose size the file
// decides (the bytes read, JSON parsing, decoded data: URIs, accessor reads, primitive storage,
// index expansion, graph nodes, instanced triangles) is charged before it is made, so a declared
// count of 2^31 fails in microseconds instead of allocating.
#include "gltf_internal.hpp"

#include <limits>

namespace cullkit::gltf_detail {

namespace {

/// a * b + c, saturating at UINT64_MAX.
std::uint64_t saturating_affine(std::uint64_t a, std::uint64_t b, std::uint64_t c) noexcept {
  constexpr std::uint64_t top = std::numeric_limits<std::uint64_t>::max();
  if (a != 0 && b > (top - c) / a) return top;
  return a * b + c;
}

std::string mib(std::uint64_t bytes) {
  const std::uint64_t tenths = bytes / (1024 * 1024 / 10);
  return std::to_string(tenths / 10) + "." + std::to_string(tenths % 10) + " MiB";
}

}  // namespace

std::uint64_t MemoryBudget::limit(const GltfLoadOptions& options) const noexcept {
  if (options.unlimited_memory) return std::numeric_limits<std::uint64_t>::max();
  const std::uint64_t derived =
      saturating_affine(options.memory_factor, input_bytes, options.memory_allowance);
  return derived < options.max_memory_bytes ? derived : options.max_memory_bytes;
}

void LoadContext::charge(std::uint64_t bytes, const std::string& json_path, const std::string& what) {
  const std::uint64_t limit = budget.limit(options);
  if (bytes > limit || budget.charged > limit - bytes) {
    if (options.charged_bytes != nullptr) *options.charged_bytes = budget.charged;
    const bool capped =
        options.max_memory_bytes <
        saturating_affine(options.memory_factor, budget.input_bytes, options.memory_allowance);
    fail(json_path,
         what + " needs " + std::to_string(bytes) + " bytes, beyond the loader's memory budget of " +
             mib(limit) + " (" +
             (capped ? "max_memory_bytes"
                     : std::to_string(options.memory_factor) + "x the " + std::to_string(budget.input_bytes) +
                           " input bytes + " + mib(options.memory_allowance)) +
             ", " + mib(budget.charged) + " already used; trusted files: --no-memory-budget)");
  }
  budget.charged += bytes;
  if (options.charged_bytes != nullptr) *options.charged_bytes = budget.charged;
}

}  // namespace cullkit::gltf_detail
