#pragma once
// What an engine hands Culler::add_object() for one object, the ids it gets back, and what
// Culler::update() reports. See "Engine objects and the update model" in culler.hpp.
#include <cullkit/scene/aabb.hpp>

#include <glm/glm.hpp>

#include <cstdint>
#include <span>

namespace cullkit {

/// Stable id of an object: also its index in CullOutputs::objects and every per-object accessor.
/// Valid from add_object() until remove_object(); a removed id may be handed out again later.
using ObjectId = std::uint32_t;
/// No object.
inline constexpr std::uint32_t no_object = 0xffffffffu;

/// Triangles an object is drawn with as an occluder: spans into the engine's own memory, never
/// copied. They must stay valid and unchanged until the object is removed or the Culler is
/// destroyed (cull() reads them when the occlusion stage runs).
struct OccluderMesh {
  std::span<const glm::vec3> positions;    ///< Local-space vertex positions.
  std::span<const std::uint32_t> indices;  ///< 3 per triangle into positions.
};

/// One object as an engine registers it.
struct ObjectDesc {
  /// Local-space box of everything drawn for the object; empty = the box of occluder.positions.
  Aabb local_bounds;
  glm::mat4 world{1.0f};       ///< Local-to-world affine matrix (the last row is ignored).
  OccluderMesh occluder;       ///< Optional occluder triangles (empty = never drawn as occluder).
  std::uint32_t triangles{0};  ///< Triangles the object draws (counters only); 0 = the occluder's.
};

/// Result of adding, moving or removing an object (hot path: no exceptions).
enum class ObjectStatus : std::uint8_t {
  ok = 0,        ///< Done (queued until Culler::update()).
  invalid_id,    ///< No live object has this id.
  non_finite,    ///< A matrix entry, bound or occluder position is NaN or infinite, or the
                 ///< world box could reach past 1e38 (float overflow).
  invalid_mesh,  ///< Occluder indices out of range or not a multiple of 3, or no bounds at all.
  full,          ///< 2^32 - 2 objects already.
};

/// What one Culler::update() did.
struct UpdateStats {
  std::uint32_t moved{0};         ///< Objects given a new matrix.
  std::uint32_t added{0};         ///< Objects added.
  std::uint32_t removed{0};       ///< Objects removed.
  bool rebuilt{false};            ///< The structure (for the BVH: its moving tree or both trees) was rebuilt
                                  ///< (see the update model in culler.hpp).
  std::uint32_t moving{0};        ///< BVH: objects in the moving tree or waiting for it (0 otherwise).
  double sah_ratio{0.0};          ///< BVH: SAH cost now / right after its last build, the larger over the
                                  ///< static and moving trees (1 otherwise).
  double sah_cost{0.0};           ///< BVH: SAH cost now of both trees culled side by side (costs 1, relative
                                  ///< to the area of their roots' union; 0 otherwise).
  bool rebuild_in_flight{false};  ///< BVH, background_rebuild: a rebuild runs on the worker (the
                                  ///< current trees are refit and culled meanwhile).
  double ms{0.0};                 ///< Wall time of the update.
};

/// Name of an object status.
[[nodiscard]] const char* to_string(ObjectStatus status) noexcept;

}  // namespace cullkit
