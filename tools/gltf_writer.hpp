#pragma once
// Writes a Scene as glTF 2.0 (tinygltf's writer): meshes, materials (base colour, doubleSided),
// the node hierarchy with local transforms, and cells/portals in the node extras conventions of
// docs/portals.md, so `cullkit`'s loader (and other tools) read the same scene back.
#include <cullkit/scene/scene.hpp>

#include <filesystem>

namespace cullkit::cli {

/// What write_gltf() wrote.
struct GltfWriteStats {
  std::size_t nodes{0};         ///< Nodes written (scene nodes + one per portal).
  std::size_t meshes{0};        ///< Meshes.
  std::size_t buffer_bytes{0};  ///< Bytes of vertex and index data.
};

/// Writes `scene` to `file`: binary .glb, or .gltf with a .bin beside it. Throws
/// std::runtime_error ("FILE: reason") when it cannot be written or the scene cannot be expressed.
GltfWriteStats write_gltf(const Scene& scene, const std::filesystem::path& file);

}  // namespace cullkit::cli
