// The occlusion stage's temporal rest (OcclusionConfig::futile_frames): it rests only after the
// stated number of futile frames, for the stated number of frames, probes again when the view
// turns or the frustum survivors change, and never rests where it culls.
#include <cullkit/culling/culler.hpp>
#include <cullkit/scene/mesh_generators.hpp>

#include <gtest/gtest.h>

#include "look_view.hpp"

#include <vector>

namespace cullkit {
namespace {

// Boxes of half-size `half` at the given centres.
Scene boxes(std::initializer_list<std::pair<glm::vec3, glm::vec3>> centre_half) {
  Scene s;
  for (const auto& [centre, half] : centre_half) {
    Mesh m;
    m.primitives.push_back(make_box(half));
    const std::int32_t mi = s.add_mesh(std::move(m));
    LocalTransform t;
    t.translation = centre;
    (void)s.graph.add_node(invalid_node, "box", t, mi);
  }
  s.graph.update_all();
  return s;
}

// Eight unit boxes side by side along x at z = 0: occlusion hides none of them from +z.
Scene row_of_boxes() {
  Scene s;
  Mesh m;
  m.primitives.push_back(make_box(glm::vec3(0.4f)));
  const std::int32_t mi = s.add_mesh(std::move(m));
  for (int i = 0; i < 8; ++i) {
    LocalTransform t;
    t.translation = glm::vec3(static_cast<float>(i) - 3.5f, 0.0f, 0.0f);
    (void)s.graph.add_node(invalid_node, "box", t, mi);
  }
  s.graph.update_all();
  return s;
}

CullerConfig occlusion_config() {
  CullerConfig cfg;
  cfg.stages = CullStage::frustum | CullStage::occlusion;
  return cfg;
}

struct Frame {
  bool rested;
  std::size_t culled;
  bool depth_kept;
};

Frame cull_once(const Culler& c, CullContext& ctx, const View& view) {
  std::vector<CullReason> out(c.object_count());
  CullStats st;
  EXPECT_EQ(c.cull(view, ctx, {out, {}}, &st), CullStatus::ok);
  std::size_t culled = 0;
  for (CullReason r : out) culled += r == CullReason::occlusion ? 1 : 0;
  return {st.occlusion_rested, culled, !ctx.occlusion_depth().empty()};
}

TEST(OcclusionRest, RestsAfterFutileFramesThenProbes) {
  const Culler c = Culler::build(row_of_boxes(), occlusion_config());
  const OcclusionConfig& oc = c.config().occlusion;
  ASSERT_GT(oc.futile_frames, 0u);
  CullContext ctx = c.make_context();
  const View view = look_view(glm::vec3(0, 0, 12), glm::vec3(0, 0, -1), 320, 180, 100.0f);
  std::uint32_t frame = 0;
  for (; frame < oc.futile_frames; ++frame) {
    const Frame f = cull_once(c, ctx, view);
    EXPECT_FALSE(f.rested) << "frame " << frame;
    EXPECT_TRUE(f.depth_kept) << "frame " << frame;
  }
  for (std::uint32_t k = 0; k < oc.rest_frames; ++k, ++frame) {
    const Frame f = cull_once(c, ctx, view);
    EXPECT_TRUE(f.rested) << "frame " << frame;
    EXPECT_FALSE(f.depth_kept) << "a resting stage has no depth, frame " << frame;
    EXPECT_EQ(f.culled, 0u);
  }
  EXPECT_FALSE(cull_once(c, ctx, view).rested) << "the probe after the rest runs";
  EXPECT_TRUE(cull_once(c, ctx, view).rested) << "a futile probe rests again at once";
}

TEST(OcclusionRest, TurningOrChangedSurvivorsProbe) {
  const Culler c = Culler::build(row_of_boxes(), occlusion_config());
  const OcclusionConfig& oc = c.config().occlusion;
  CullContext ctx = c.make_context();
  const View ahead = look_view(glm::vec3(0, 0, 12), glm::vec3(0, 0, -1), 320, 180, 100.0f);
  for (std::uint32_t k = 0; k <= oc.futile_frames; ++k) (void)cull_once(c, ctx, ahead);
  ASSERT_TRUE(cull_once(c, ctx, ahead).rested);
  // Turned by 10 degrees (more than reprobe_degrees = 5): the stage runs.
  const float a = glm::radians(10.0f);
  const View turned =
      look_view(glm::vec3(0, 0, 12), glm::vec3(std::sin(a), 0, -std::cos(a)), 320, 180, 100.0f);
  EXPECT_FALSE(cull_once(c, ctx, turned).rested);
  // Turned by 1 degree from there: still futile, rests.
  const float b = glm::radians(11.0f);
  EXPECT_TRUE(
      cull_once(c, ctx,
                look_view(glm::vec3(0, 0, 12), glm::vec3(std::sin(b), 0, -std::cos(b)), 320, 180, 100.0f))
          .rested);
  // Same direction, moved close to the right end of the row: most boxes leave the frustum.
  EXPECT_FALSE(
      cull_once(c, ctx, look_view(glm::vec3(3.5f, 0, 2.5f), glm::vec3(0, 0, -1), 320, 180, 100.0f)).rested);
}

// Counts the frames of the rest that starts now (the next frames that rest, up to `limit`).
std::uint32_t rest_length(const Culler& c, CullContext& ctx, const View& view, std::uint32_t limit) {
  std::uint32_t n = 0;
  while (n < limit && cull_once(c, ctx, view).rested) ++n;
  return n;
}

TEST(OcclusionRest, FutileProbesDoubleTheRestUpToTheLimit) {
  CullerConfig cfg = occlusion_config();
  cfg.occlusion.max_rest_doublings = 3;
  const Culler c = Culler::build(row_of_boxes(), cfg);
  const OcclusionConfig& oc = c.config().occlusion;
  CullContext ctx = c.make_context();
  const View view = look_view(glm::vec3(0, 0, 12), glm::vec3(0, 0, -1), 320, 180, 100.0f);
  for (std::uint32_t k = 0; k < oc.futile_frames; ++k) ASSERT_FALSE(cull_once(c, ctx, view).rested);
  const std::uint32_t limit = 100 * oc.rest_frames;
  EXPECT_EQ(rest_length(c, ctx, view, limit), oc.rest_frames);  // ended by a (futile) probe
  EXPECT_EQ(rest_length(c, ctx, view, limit), 2 * oc.rest_frames);
  EXPECT_EQ(rest_length(c, ctx, view, limit), 4 * oc.rest_frames);
  EXPECT_EQ(rest_length(c, ctx, view, limit), 8 * oc.rest_frames);
  EXPECT_EQ(rest_length(c, ctx, view, limit), 8 * oc.rest_frames) << "capped at 2^max_rest_doublings";
  // The turn that ends a rest doubles too: 8 x 5 = 40 degrees now, so 30 degrees rests on.
  const float a = glm::radians(30.0f);
  EXPECT_TRUE(
      cull_once(c, ctx,
                look_view(glm::vec3(0, 0, 12), glm::vec3(std::sin(a), 0, -std::cos(a)), 320, 180, 100.0f))
          .rested);
  const float b = glm::radians(75.0f);
  EXPECT_FALSE(
      cull_once(c, ctx,
                look_view(glm::vec3(0, 0, 12), glm::vec3(std::sin(b), 0, -std::cos(b)), 320, 180, 100.0f))
          .rested);
}

TEST(OcclusionRest, ACullingProbeStartsTheBackoffOver) {
  // A wall hides three boxes from +z; looking the other way nothing is in view.
  const Scene s = boxes({{glm::vec3(0, 0, 0), glm::vec3(4, 4, 0.2f)},
                         {glm::vec3(0, 0, -3), glm::vec3(0.3f)},
                         {glm::vec3(1, 1, -4), glm::vec3(0.3f)},
                         {glm::vec3(-1, 0.5f, -5), glm::vec3(0.3f)}});
  const Culler c = Culler::build(s, occlusion_config());
  const OcclusionConfig& oc = c.config().occlusion;
  CullContext ctx = c.make_context();
  const View away = look_view(glm::vec3(0, 0, 8), glm::vec3(0, 0, 1), 320, 180, 100.0f);
  const View wall = look_view(glm::vec3(0, 0, 8), glm::vec3(0, 0, -1), 320, 180, 100.0f);
  const std::uint32_t limit = 100 * oc.rest_frames;
  for (std::uint32_t k = 0; k < oc.futile_frames; ++k) ASSERT_FALSE(cull_once(c, ctx, away).rested);
  EXPECT_EQ(rest_length(c, ctx, away, limit), oc.rest_frames);
  EXPECT_EQ(rest_length(c, ctx, away, limit), 2 * oc.rest_frames);
  // Turning to the wall probes (the turn is 180 degrees) and culls: the backoff starts over.
  const Frame f = cull_once(c, ctx, wall);
  EXPECT_FALSE(f.rested);
  EXPECT_EQ(f.culled, 3u);
  for (std::uint32_t k = 0; k < oc.futile_frames; ++k) ASSERT_FALSE(cull_once(c, ctx, away).rested);
  EXPECT_EQ(rest_length(c, ctx, away, limit), oc.rest_frames);
}

TEST(OcclusionRest, NeverRestsWhereItCulls) {
  // A wall hides three small boxes behind it every frame.
  const Scene s = boxes({{glm::vec3(0, 0, 0), glm::vec3(4, 4, 0.2f)},
                         {glm::vec3(0, 0, -3), glm::vec3(0.3f)},
                         {glm::vec3(1, 1, -4), glm::vec3(0.3f)},
                         {glm::vec3(-1, 0.5f, -5), glm::vec3(0.3f)}});
  const Culler c = Culler::build(s, occlusion_config());
  CullContext ctx = c.make_context();
  const View view = look_view(glm::vec3(0, 0, 8), glm::vec3(0, 0, -1), 320, 180, 100.0f);
  for (int frame = 0; frame < 40; ++frame) {
    const Frame f = cull_once(c, ctx, view);
    EXPECT_FALSE(f.rested) << "frame " << frame;
    EXPECT_EQ(f.culled, 3u) << "frame " << frame;
  }
}

TEST(OcclusionRest, ZeroFutileFramesNeverRests) {
  CullerConfig cfg = occlusion_config();
  cfg.occlusion.futile_frames = 0;
  const Culler c = Culler::build(row_of_boxes(), cfg);
  CullContext ctx = c.make_context();
  const View view = look_view(glm::vec3(0, 0, 12), glm::vec3(0, 0, -1), 320, 180, 100.0f);
  for (int frame = 0; frame < 40; ++frame) EXPECT_FALSE(cull_once(c, ctx, view).rested) << "frame " << frame;
}

}  // namespace
}  // namespace cullkit
