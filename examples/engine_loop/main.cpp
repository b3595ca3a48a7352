// An engine's frame loop over the culling library alone (public headers of the installed
// package, no Scene): the engine owns its objects (a box mesh shared by every instance, a world
// matrix each), registers them with Culler::add_object(), and per frame moves 10% of them,
// removes and adds a few, calls Culler::update() and culls the camera's view, printing the
// per-frame counters. Copy this loop into an engine: only the four marked calls are cullkit.
#include <cullkit/culling/culler.hpp>
#include <cullkit/raster/camera.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

namespace {

// The engine's own data: one mesh (a unit cube, 8 vertices, 12 triangles) and its instances.
const std::vector<glm::vec3> cube_positions = {
    {-0.5f, -0.5f, -0.5f}, {0.5f, -0.5f, -0.5f}, {0.5f, 0.5f, -0.5f}, {-0.5f, 0.5f, -0.5f},
    {-0.5f, -0.5f, 0.5f},  {0.5f, -0.5f, 0.5f},  {0.5f, 0.5f, 0.5f},  {-0.5f, 0.5f, 0.5f}};
const std::vector<std::uint32_t> cube_indices = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                                 3, 7, 6, 3, 6, 2, 0, 4, 7, 0, 7, 3, 1, 2, 6, 1, 6, 5};

struct EngineObject {
  glm::vec3 home;  // where it starts
  glm::vec3 size;  // box scale
  float speed;     // rad/s around its home (0 = static)
  cullkit::ObjectId id;
};

glm::mat4 model_matrix(const EngineObject& e, float t) {
  const glm::vec3 at = e.home + 10.0f * glm::vec3(std::cos(e.speed * t) - 1.0f, 0.0f, std::sin(e.speed * t));
  glm::mat4 m(1.0f);
  m[0][0] = e.size.x, m[1][1] = e.size.y, m[2][2] = e.size.z;
  m[3] = glm::vec4(at, 1.0f);
  return m;
}

// Deterministic pseudo-random numbers in [0, 1) (the engine's own).
float next_random(std::uint32_t& state) {
  state = state * 1664525u + 1013904223u;
  return static_cast<float>(state >> 8) * (1.0f / 16777216.0f);
}

}  // namespace

int main() {
  constexpr int grid = 100;  // 10,000 objects on a 100 x 100 grid, 12 m apart
  cullkit::CullerConfig config;
  config.structure = cullkit::CullStructure::bvh;
  config.stages = cullkit::CullStage::frustum | cullkit::CullStage::occlusion;
  cullkit::Culler culler = cullkit::Culler::create(config);  // (1) an empty culler
  culler.reserve_objects(grid * grid + 64);

  std::vector<EngineObject> objects;
  std::uint32_t rng = 7;
  for (int z = 0; z < grid; ++z) {
    for (int x = 0; x < grid; ++x) {
      EngineObject e;
      e.home =
          glm::vec3(12.0f * static_cast<float>(x - grid / 2), 0.0f, 12.0f * static_cast<float>(z - grid / 2));
      e.size = glm::vec3(4.0f + 4.0f * next_random(rng), 2.0f + 30.0f * next_random(rng),
                         4.0f + 4.0f * next_random(rng));
      e.home.y = 0.5f * e.size.y;
      e.speed = next_random(rng) < 0.1f ? 0.5f + next_random(rng) : 0.0f;  // 10% move
      cullkit::ObjectDesc desc;
      desc.world = model_matrix(e, 0.0f);
      desc.occluder = {cube_positions, cube_indices};                            // spans: never copied
      if (culler.add_object(desc, e.id) != cullkit::ObjectStatus::ok) return 1;  // (2) register
      objects.push_back(e);
    }
  }

  (void)culler.update();  // the registrations take effect (builds the BVH)
  cullkit::CullContext context = culler.make_context();
  std::vector<cullkit::CullReason> reasons;
  int failures = 0;
  for (int frame = 0; frame < 10; ++frame) {
    const float t = static_cast<float>(frame + 1) / 30.0f;
    // Simulation: one object leaves, one arrives, the moving ones get new matrices.
    EngineObject& leaving = objects[static_cast<std::size_t>(frame) * 37];
    if (culler.remove_object(leaving.id) != cullkit::ObjectStatus::ok) return 3;
    leaving.speed = 0.0f;
    leaving.id = cullkit::no_object;
    std::size_t moved = 0;
    for (const EngineObject& e : objects) {
      if (e.speed == 0.0f) continue;
      if (culler.set_world(e.id, model_matrix(e, t)) != cullkit::ObjectStatus::ok) return 2;  // (3) move
      ++moved;
    }
    EngineObject arrival{glm::vec3(0.0f, 5.0f, 20.0f * static_cast<float>(frame)),
                         glm::vec3(6.0f, 10.0f, 6.0f), 0.0f, 0};
    cullkit::ObjectDesc desc;
    desc.world = model_matrix(arrival, t);
    desc.occluder = {cube_positions, cube_indices};
    if (culler.add_object(desc, arrival.id) != cullkit::ObjectStatus::ok) return 4;
    objects.push_back(arrival);
    const cullkit::UpdateStats us = culler.update();  // (4) apply the frame's changes

    // The camera walks down the middle street.
    const glm::vec3 eye(6.0f, 3.0f, 400.0f - 20.0f * static_cast<float>(frame));
    const cullkit::View view = cullkit::make_view(
        cullkit::look_at_matrix(eye, eye + glm::vec3(0.2f, -0.05f, -1.0f), glm::vec3(0, 1, 0)),
        cullkit::perspective_matrix(1.0f, 16.0f / 9.0f, 0.1f, 2000.0f), 1280, 720);
    reasons.resize(culler.object_count());
    cullkit::CullStats stats;
    const cullkit::CullStatus status = culler.cull(view, context, {reasons, {}}, &stats);
    if (status != cullkit::CullStatus::ok) {
      std::printf("frame %d: %s\n", frame, cullkit::to_string(status));
      return 5;
    }
    std::printf(
        "frame %d: moved %zu (update %u moved, %u added, %u removed, %.3f ms%s), visible %zu of %zu "
        "(frustum culled %zu, occlusion culled %zu), cull %.3f ms\n",
        frame, moved, us.moved, us.added, us.removed, us.ms, us.rebuilt ? ", rebuilt" : "",
        static_cast<std::size_t>(stats.objects_visible), culler.object_count(),
        static_cast<std::size_t>(stats.frustum.objects_culled),
        static_cast<std::size_t>(stats.occlusion.objects_culled), stats.total_ms);
    if (stats.objects_visible == 0 || us.moved != moved || us.added != 1 || us.removed != 1) ++failures;
  }
  return failures == 0 ? 0 : 6;
}
