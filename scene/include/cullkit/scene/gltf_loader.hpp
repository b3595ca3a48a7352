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
};

/// Loads a glTF file. Throws LoadError naming the file, JSON path and reason.
[[nodiscard]] Scene load_gltf(const std::filesystem::path& file, const GltfLoadOptions& options = {});
/// Loads a glTF from memory (`.glb` when it starts with the GLB magic); `base_dir` resolves
/// relative URIs, `name` is used in errors. Throws LoadError.
[[nodiscard]] Scene load_gltf_from_memory(const void* data, std::size_t size,
                                          const std::filesystem::path& base_dir, const std::string& name,
                                          const GltfLoadOptions& options = {});

}  // namespace cullkit
