// Private helpers shared by the index builders: input validation with clear messages and the
// conversion of spheres and triangles to boxes.
#pragma once
#include <cullkit/spatial/build_error.hpp>
#include <cullkit/spatial/primitive.hpp>

#include <string>
#include <vector>

namespace cullkit::detail {

/// Throws SpatialBuildError when n exceeds max_index_primitives.
inline void check_count(const char* who, std::size_t n, const char* what = "primitives") {
  if (n > max_index_primitives) {
    throw SpatialBuildError(std::string(who) + ": " + std::to_string(n) + " " + what +
                            " exceed the 32-bit index limit (" + std::to_string(max_index_primitives) + ")");
  }
}

/// Validated boxes and ids of box primitives (into vectors of Aabb and PrimitiveId, any allocator).
template <class Boxes, class Ids>
void boxes_from(const char* who, std::span<const BoxPrimitive> prims, Boxes& boxes, Ids& ids) {
  check_count(who, prims.size());
  boxes.resize(prims.size());
  ids.resize(prims.size());
  for (std::size_t i = 0; i < prims.size(); ++i) {
    if (!is_valid_bounds(prims[i].bounds)) {
      throw SpatialBuildError(std::string(who) + ": primitive " + std::to_string(i) + " (id " +
                              std::to_string(prims[i].id) + ") has NaN, infinite or inverted bounds");
    }
    boxes[i] = prims[i].bounds;
    ids[i] = prims[i].id;
  }
}

/// Validated boxes (of the spheres) and ids of sphere primitives.
template <class Boxes, class Ids>
void boxes_from(const char* who, std::span<const SpherePrimitive> prims, Boxes& boxes, Ids& ids) {
  check_count(who, prims.size());
  boxes.resize(prims.size());
  ids.resize(prims.size());
  for (std::size_t i = 0; i < prims.size(); ++i) {
    if (!is_valid_bounds(prims[i].bounds)) {
      throw SpatialBuildError(std::string(who) + ": sphere primitive " + std::to_string(i) + " (id " +
                              std::to_string(prims[i].id) + ") has a NaN/infinite centre or a bad radius");
    }
    boxes[i] = box_of(prims[i].bounds);
    ids[i] = prims[i].id;
  }
}

/// Validates a triangle mesh view (index count, ranges, finite vertices).
inline void check_mesh(const char* who, const TriangleMeshView& mesh) {
  if (mesh.indices.size() % 3 != 0) {
    throw SpatialBuildError(std::string(who) + ": index count " + std::to_string(mesh.indices.size()) +
                            " is not a multiple of 3");
  }
  check_count(who, mesh.triangle_count(), "triangles");
  for (std::size_t i = 0; i < mesh.indices.size(); ++i) {
    if (mesh.indices[i] >= mesh.positions.size()) {
      throw SpatialBuildError(std::string(who) + ": index " + std::to_string(i) + " = " +
                              std::to_string(mesh.indices[i]) + " is out of range (" +
                              std::to_string(mesh.positions.size()) + " vertices)");
    }
  }
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    if (!is_finite(mesh.positions[i])) {
      throw SpatialBuildError(std::string(who) + ": vertex " + std::to_string(i) +
                              " has a NaN or infinite coordinate");
    }
  }
}

/// Validated triangle boxes, ids = triangle index.
template <class Boxes, class Ids>
void boxes_from(const char* who, const TriangleMeshView& mesh, Boxes& boxes, Ids& ids) {
  check_mesh(who, mesh);
  const std::size_t n = mesh.triangle_count();
  boxes.resize(n);
  ids.resize(n);
  for (std::size_t t = 0; t < n; ++t) {
    Aabb b;
    b.expand(mesh.vertex(t, 0));
    b.expand(mesh.vertex(t, 1));
    b.expand(mesh.vertex(t, 2));
    boxes[t] = b;
    ids[t] = static_cast<PrimitiveId>(t);
  }
}

/// Surface area 2(xy + yz + zx), 0 for an empty box (inline for the build loops).
inline float area(const Aabb& b) noexcept {
  if (b.empty()) return 0.0f;
  const glm::vec3 s = b.max - b.min;
  return 2.0f * (s.x * s.y + s.y * s.z + s.z * s.x);
}

}  // namespace cullkit::detail
