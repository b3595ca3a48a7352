// SharedRevision and SceneGraph::structure_revision(): observers follow moves and outlive the
// owner, a copy is independent, assigning over an owner is a change; add_node() and
// set_mesh_bounds() advance the graph's revision, set_local() and update() do not;
// first_dirty_node() names the node waiting for update().
#include <cullkit/scene/scene_graph.hpp>
#include <cullkit/scene/shared_revision.hpp>

#include <gtest/gtest.h>

#include <memory>
#include <utility>

namespace cullkit {
namespace {

TEST(SharedRevision, ObserversFollowMovesAndOutliveTheOwner) {
  auto owner = std::make_unique<SharedRevision>();
  const auto seen = owner->observe();
  ASSERT_NE(seen, nullptr);
  EXPECT_EQ(seen->load(), 0u);
  owner->bump();
  EXPECT_EQ(seen->load(), 1u);
  SharedRevision moved = std::move(*owner);
  EXPECT_EQ(owner->value(), 0u);  // moved from: no counter
  EXPECT_EQ(owner->observe(), nullptr);
  owner->bump();  // harmless on a moved-from owner
  EXPECT_EQ(seen->load(), 1u);
  moved.bump();
  EXPECT_EQ(seen->load(), 2u);  // the observer follows the moved-to owner
  owner.reset();
  EXPECT_EQ(seen->load(), 2u);
  {
    const SharedRevision gone = std::move(moved);
    (void)gone;
  }
  EXPECT_EQ(seen->load(), 2u);  // the counter outlives every owner while observed
}

TEST(SharedRevision, CopiesAreIndependentAndAssignmentIsAChange) {
  SharedRevision a;
  a.bump();
  const auto seen_a = a.observe();
  SharedRevision b = a;  // new counter, same value
  EXPECT_EQ(b.value(), 1u);
  EXPECT_NE(b.observe(), seen_a);
  b.bump();
  EXPECT_EQ(seen_a->load(), 1u);
  SharedRevision c;
  const auto seen_c = c.observe();
  c = a;  // copy-assigned over: c's observers see a change, past both values
  EXPECT_GT(seen_c->load(), 1u);
  EXPECT_EQ(c.observe(), seen_c);
  const std::uint64_t before = seen_c->load();
  c = SharedRevision{};  // move-assigned over: the replaced counter is bumped
  EXPECT_EQ(seen_c->load(), before + 1);
  EXPECT_NE(c.observe(), seen_c);
}

TEST(SceneGraphRevision, StructuralChangesOnly) {
  SceneGraph g;
  const std::int32_t mesh = g.add_mesh_bounds(BoundingVolumes{});
  const std::uint64_t r0 = g.structure_revision().value();
  EXPECT_EQ(g.first_dirty_node(), invalid_node);
  const NodeId a = g.add_node(invalid_node, "a", LocalTransform{}, mesh);
  EXPECT_GT(g.structure_revision().value(), r0);
  EXPECT_EQ(g.first_dirty_node(), a);
  g.update();
  EXPECT_EQ(g.first_dirty_node(), invalid_node);
  const std::uint64_t r1 = g.structure_revision().value();
  LocalTransform t;
  t.translation = glm::vec3(1, 2, 3);
  g.set_local(a, t);
  EXPECT_EQ(g.first_dirty_node(), a);
  g.update();
  EXPECT_EQ(g.structure_revision().value(), r1);  // moving is not a structural change
  g.set_mesh_bounds(mesh, BoundingVolumes{});
  EXPECT_GT(g.structure_revision().value(), r1);
  EXPECT_GT(g.capacity_bytes(), 0u);
  // A graph refilled after being moved from is observable again, on a counter of its own.
  const auto old = g.structure_revision().observe();
  SceneGraph taken = std::move(g);
  EXPECT_EQ(taken.structure_revision().observe(), old);
  (void)g.add_mesh_bounds(BoundingVolumes{});
  (void)g.add_node(invalid_node, "again", LocalTransform{}, 0);
  ASSERT_NE(g.structure_revision().observe(), nullptr);
  EXPECT_NE(g.structure_revision().observe(), old);
}

}  // namespace
}  // namespace cullkit
