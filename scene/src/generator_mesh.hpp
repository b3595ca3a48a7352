#pragma once
// Internal: the one-primitive meshes the scene generators register (one material colour each).
#include <cullkit/scene/mesh.hpp>

#include <string>
#include <utility>

namespace cullkit::detail {

/// A mesh named `name` holding `p` alone, drawn in `colour` (linear RGBA).
inline Mesh single_primitive_mesh(std::string name, Primitive p, glm::vec4 colour) {
  p.base_color = colour;
  Mesh m;
  m.name = std::move(name);
  m.primitives.push_back(std::move(p));
  return m;
}

}  // namespace cullkit::detail
