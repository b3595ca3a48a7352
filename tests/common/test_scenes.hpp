#pragma once
// Small scenes the culling tests share.
#include <cullkit/scene/mesh_generators.hpp>
#include <cullkit/scene/scene.hpp>

#include <glm/glm.hpp>

#include <span>
#include <utility>

namespace cullkit::test {

// One node holding one mesh of one primitive, at local transform `t`.
inline Scene one_mesh_scene(Primitive prim, const LocalTransform& t = {}) {
  Scene s;
  Mesh m;
  m.primitives.push_back(std::move(prim));
  const std::int32_t mi = s.add_mesh(std::move(m));
  (void)s.graph.add_node(invalid_node, "thing", t, mi);
  s.graph.update_all();
  return s;
}

// Object 0: `front` at the origin; objects 1..: boxes of half size `box_half` at `behind`.
inline Scene mesh_and_boxes(Primitive front, float box_half, std::span<const glm::vec3> behind) {
  Scene s = one_mesh_scene(std::move(front));
  Mesh box;
  box.primitives.push_back(make_box(glm::vec3(box_half)));
  const std::int32_t bi = s.add_mesh(std::move(box));
  for (const glm::vec3& p : behind) {
    LocalTransform t;
    t.translation = p;
    (void)s.graph.add_node(invalid_node, "box", t, bi);
  }
  s.graph.update_all();
  return s;
}

}  // namespace cullkit::test
