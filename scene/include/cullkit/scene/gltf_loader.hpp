#pragma once
// glTF 2.0 loading (.gltf with .bin or data URIs, .glb) with validation beyond tinygltf.
#include <cullkit/scene/scene.hpp>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

namespace cullkit {

/// Limits and choices for load_gltf().
struct GltfLoadOptions {
  int scene{-1};                             ///< Scene index; -1 = the default scene (or 0).
  std::uint64_t max_file_bytes{1ull << 31};  ///< Refuse larger files/buffers.
  std::uint64_t max_triangles{1ull << 28};   ///< Refuse scenes with more triangles.
  std::uint64_t max_nodes{1ull << 24};       ///< Refuse more nodes (instancing included).
  /// Trusted files only: let buffer and image URIs resolve outside the scene's folder (absolute
  /// paths, `..`, symlinks leading out). Off: such a buffer is a LoadError, such an image is
  /// not opened (a warning that does not tell whether the file exists).
  bool allow_outside_uris{false};
  /// Trusted files only: no memory budget (the limits above still apply).
  bool unlimited_memory{false};
  /// Memory budget = min(max_memory_bytes, memory_factor * input bytes + memory_allowance),
  /// input bytes = the file plus the external buffers it names (docs/gltf.md, "Safe loading").
  std::uint64_t memory_factor{10};              ///< Multiple of the input bytes (see above).
  std::uint64_t memory_allowance{64ull << 20};  ///< Fixed part of the budget (64 MiB).
  std::uint64_t max_memory_bytes{2ull << 30};   ///< Explicit cap of the budget (2 GiB).
  /// When set, receives the bytes charged against the budget (also when the load fails: then
  /// the bytes charged before the refused request).
  std::uint64_t* charged_bytes{nullptr};
};

/// Loads a glTF file. Throws LoadError naming the file, JSON path and reason.
[[nodiscard]] Scene load_gltf(const std::filesystem::path& file, const GltfLoadOptions& options = {});
/// Loads a glTF from memory (`.glb` when it starts with the GLB magic); `base_dir` resolves
/// relative URIs, `name` is used in errors. Throws LoadError.
[[nodiscard]] Scene load_gltf_from_memory(const void* data, std::size_t size,
                                          const std::filesystem::path& base_dir, const std::string& name,
                                          const GltfLoadOptions& options = {});

}  // namespace cullkit
