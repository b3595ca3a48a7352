// No allocation per frame, counted for real: this executable replaces every global operator
// new/delete form with a counting version and asserts that frames 2..N of cull() and 2-view
// cull_views() allocate nothing, for every CullStructure and every stage combination, on generated
// city, rooms and clustered scatter scenes, with perspective and orthographic views and both depth
// conventions. (Its own executable: the replaced operators apply to the whole binary.)
#include <cullkit/culling/culler.hpp>
#include <cullkit/raster/camera.hpp>
#include <cullkit/scene/open_scene.hpp>
#include <cullkit/scene/scene_generators.hpp>
#include <cullkit/scene/scene_motion.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <string>
#include <vector>

// The replacement operator delete frees with std::free what the replacement operator new took
// from std::malloc; GCC (at -O1, where it inlines them into their callers differently) reads
// that as freeing an operator new pointer.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {

// Whether allocations are counted now (only around the frames under test, on any thread).
std::atomic<bool> counting{false};
// Allocations made while counting.
std::atomic<std::size_t> allocations{0};

// malloc-backed allocation that counts while `counting` is set; null on failure.
void* counted_malloc(std::size_t size) noexcept {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}

// Aligned form of counted_malloc (alignment: a power of two, as operator new guarantees).
void* counted_aligned_malloc(std::size_t size, std::align_val_t alignment) noexcept {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
  void* p = nullptr;
  const std::size_t align = std::max(static_cast<std::size_t>(alignment), sizeof(void*));
  return posix_memalign(&p, align, size == 0 ? 1 : size) == 0 ? p : nullptr;
}

// The throwing forms: bad_alloc instead of null.
void* counted_or_throw(void* p) {
  if (p == nullptr) throw std::bad_alloc();
  return p;
}

}  // namespace

// Every replaceable global allocation function ([new.delete]); the deallocation forms all free().
void* operator new(std::size_t size) {
  return counted_or_throw(counted_malloc(size));
}
void* operator new[](std::size_t size) {
  return counted_or_throw(counted_malloc(size));
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return counted_malloc(size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return counted_malloc(size);
}
void* operator new(std::size_t size, std::align_val_t alignment) {
  return counted_or_throw(counted_aligned_malloc(size, alignment));
}
void* operator new[](std::size_t size, std::align_val_t alignment) {
  return counted_or_throw(counted_aligned_malloc(size, alignment));
}
void* operator new(std::size_t size, std::align_val_t alignment, const std::nothrow_t&) noexcept {
  return counted_aligned_malloc(size, alignment);
}
void* operator new[](std::size_t size, std::align_val_t alignment, const std::nothrow_t&) noexcept {
  return counted_aligned_malloc(size, alignment);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  std::free(p);
}

namespace cullkit {
namespace {

// Allocations made by `work` (on any thread while it runs).
template <class Work>
std::size_t allocations_during(Work&& work) {
  allocations.store(0);
  counting.store(true);
  work();
  counting.store(false);
  return allocations.load();
}

// Frame i of a camera path inside `bounds`: circling the centre at a third of the smaller
// horizontal half extent, looking outwards and slightly down; every 3rd view is orthographic and
// every 4th reversed-Z. Frame 0 (the warm-up) is perspective with standard depth.
View path_view(const Aabb& bounds, int i) {
  const glm::vec3 centre = bounds.center(), half = 0.5f * (bounds.max - bounds.min);
  const float radius = std::max(0.1f, std::min(half.x, half.z) / 3.0f);
  const float reach = std::max(1.0f, 2.0f * glm::length(half));
  const float a = 0.61f * static_cast<float>(i);
  const glm::vec3 eye = centre + glm::vec3(std::cos(a) * radius, 0.0f, std::sin(a) * radius);
  const glm::vec3 dir(std::sin(a), -0.15f, std::cos(a));
  const DepthConvention depth = i % 4 == 3 ? DepthConvention::reversed : DepthConvention::standard;
  const float aspect = 320.0f / 180.0f;
  const float extent = 0.25f * reach;
  const glm::mat4 projection = i % 3 == 2 ? orthographic_matrix(-extent * aspect, extent * aspect, -extent,
                                                                extent, 0.05f, reach, depth)
                                          : perspective_matrix(1.0f, aspect, 0.05f, reach, depth);
  return make_view(look_at_matrix(eye, eye + dir, glm::vec3(0, 1, 0)), projection, 320, 180, depth);
}

// A stage combination under test.
struct StageSet {
  const char* name;
  CullStage stages;
};

constexpr StageSet frustum_only{"frustum", CullStage::frustum};
constexpr StageSet frustum_backface{"frustum+backface", CullStage::frustum | CullStage::backface};
constexpr StageSet frustum_portal{"frustum+portal", CullStage::frustum | CullStage::portal};
constexpr StageSet frustum_occlusion{"frustum+occlusion", CullStage::frustum | CullStage::occlusion};
constexpr StageSet every_stage{"all", CullStage::all};
// Without the frustum stage every object enters the later stages.
constexpr StageSet no_frustum{"backface+occlusion", CullStage::backface | CullStage::occlusion};

constexpr CullStructure every_structure[] = {
    CullStructure::flat,   CullStructure::graph, CullStructure::octree, CullStructure::quadtree,
    CullStructure::kdtree, CullStructure::bsp,   CullStructure::bvh};

// Frames after the warm-up.
constexpr int measured_frames = 9;

// Per-stage input summed over the measured frames of one configuration (proves each stage ran).
struct StageInput {
  std::uint64_t frustum{0}, portal{0}, backface{0}, occlusion{0};
  void add(const CullStats& s) {
    frustum += s.frustum.objects_tested;
    portal += s.portal.objects_tested;
    backface += s.backface.objects_tested;
    occlusion += s.occlusion.objects_tested;
  }
};

// Checks the measured frames of one culler with `view_count` views per call; returns the stages'
// inputs. use_previous_visible is on, so last frame's visible set feeds the occluders.
StageInput expect_no_frame_allocations(const Scene& scene, const Aabb& bounds, CullStructure structure,
                                       const StageSet& set, int view_count) {
  SCOPED_TRACE(std::string(to_string(structure)) + " " + set.name + " views " + std::to_string(view_count));
  CullerConfig cfg;
  cfg.structure = structure;
  cfg.stages = set.stages;
  cfg.occlusion.use_previous_visible = true;
  const Culler culler = Culler::build(scene, cfg);
  CullContext ctx = culler.make_context();
  std::vector<std::vector<CullReason>> objects(view_count, std::vector<CullReason>(culler.object_count()));
  std::vector<std::vector<CullReason>> clusters(view_count, std::vector<CullReason>(culler.cluster_count()));
  // The optional visible-id span and count are filled too (caller-owned: no allocation).
  std::vector<std::vector<std::uint32_t>> visible_ids(view_count,
                                                      std::vector<std::uint32_t>(culler.object_count()));
  std::vector<std::size_t> visible_counts(view_count, 0);
  std::vector<CullOutputs> outputs;
  for (int v = 0; v < view_count; ++v) {
    outputs.push_back({objects[v], clusters[v], visible_ids[v], &visible_counts[v]});
  }
  std::vector<View> views(view_count);
  std::vector<CullStats> stats(view_count);
  // Frame f's views, written in place (no allocation inside the counted window).
  const auto set_views = [&](int frame) {
    for (int v = 0; v < view_count; ++v) views[v] = path_view(bounds, frame + 5 * v);
  };
  const auto cull_frame = [&]() -> CullStatus {
    if (view_count == 1) return culler.cull(views[0], ctx, outputs[0], stats.data());
    return culler.cull_views(views, ctx, outputs, stats);
  };
  set_views(0);
  EXPECT_EQ(cull_frame(), CullStatus::ok) << "warm-up";
  StageInput input;
  for (int frame = 1; frame <= measured_frames; ++frame) {
    set_views(frame);
    CullStatus status = CullStatus::ok;
    const std::size_t n = allocations_during([&] { status = cull_frame(); });
    EXPECT_EQ(status, CullStatus::ok) << "frame " << frame;
    EXPECT_EQ(n, 0u) << "frame " << frame << " allocated " << n << " times";
    for (int v = 0; v < view_count; ++v) EXPECT_EQ(visible_counts[v], stats[v].objects_visible);
    for (const CullStats& s : stats) input.add(s);
  }
  return input;
}

// Runs every structure with each of `sets` on `scene`, single and two views, and checks that each
// enabled stage saw objects.
void check_scene(const char* source, std::initializer_list<StageSet> sets) {
  SCOPED_TRACE(source);
  const Scene scene = open_scene(source);
  const Aabb bounds = compute_stats(scene).bounds;
  for (const CullStructure structure : every_structure) {
    for (const StageSet& set : sets) {
      for (const int view_count : {1, 2}) {
        const StageInput in = expect_no_frame_allocations(scene, bounds, structure, set, view_count);
        if (has_stage(set.stages, CullStage::frustum)) {
          EXPECT_GT(in.frustum, 0u) << set.name;
        }
        if (has_stage(set.stages, CullStage::backface)) {
          EXPECT_GT(in.backface, 0u) << set.name;
        }
        if (has_stage(set.stages, CullStage::occlusion)) {
          EXPECT_GT(in.occlusion, 0u) << set.name;
        }
        if (has_stage(set.stages, CullStage::portal) &&
            std::string(source).find("rooms") != std::string::npos) {
          EXPECT_GT(in.portal, 0u) << set.name;
        }
      }
    }
  }
}

// Hides `p` from the optimiser, which may otherwise drop a new/delete pair ([expr.new]).
template <class T>
T* escape(T* p) {
  asm volatile("" : : "r"(p) : "memory");
  return p;
}

TEST(AllocationCounter, CountsEveryReplacedForm) {
  struct alignas(64) Wide {
    float lanes[16];
  };
  const std::size_t n = allocations_during([] {
    delete escape(new int(1));
    delete[] escape(new int[3]);
    delete escape(new (std::nothrow) int(2));
    delete[] escape(new (std::nothrow) int[2]);
    delete escape(new Wide);
    delete[] escape(new Wide[2]);
    ::operator delete (escape(::operator new (8, std::align_val_t{32}, std::nothrow)), std::align_val_t{32});
    std::vector<double> v(100);
    v.push_back(1.0);
    escape(v.data());
  });
  EXPECT_EQ(n, 9u);
}

TEST(CullerAllocations, CityEveryStructureAndStage) {
  check_scene("gen:city:n=2000,seed=1",
              {frustum_only, frustum_backface, frustum_occlusion, every_stage, no_frustum});
}

TEST(CullerAllocations, RoomsEveryStructureAndStage) {
  check_scene("gen:rooms:n=500,seed=1",
              {frustum_only, frustum_backface, frustum_portal, frustum_occlusion, every_stage, no_frustum});
}

TEST(CullerAllocations, ClusteredScatterEveryStructureAndStage) {
  check_scene("gen:scatter:n=400,seed=9,clustered=1",
              {frustum_only, frustum_backface, frustum_occlusion, every_stage, no_frustum});
}

}  // namespace
}  // namespace cullkit

namespace cullkit {
namespace {

// Moving objects: after a warm-up over the motion's whole cycle, frames of set_world() for 10% of
// the objects + update() + cull() allocate nothing (a BVH rebuild would; the frames here stay
// under the rebuild factor, checked), for every structure and with occlusion on the BVH.
TEST(CullerAllocations, MovesAllocateNothingAfterWarmUp) {
  const char* spec = "gen:city:n=3000,seed=21,moving=0.1";
  Scene scene = generate_scene(spec);
  const SceneMotion motion = generate_motion(scene, motion_params(spec));
  ASSERT_FALSE(motion.nodes.empty());
  // One cycle of poses computed up front: the counted frames only hand matrices over.
  constexpr int poses = 16;
  std::vector<std::vector<glm::mat4>> world(poses);
  for (int p = 0; p < poses; ++p) {
    motion.apply(scene.graph, 0.05 * p);
    scene.graph.update();
    for (const NodeId n : motion.nodes) world[p].push_back(scene.graph.world(n));
  }
  const Aabb bounds = compute_stats(scene).bounds;
  for (const CullStructure st : every_structure) {
    for (const CullStage stages : {CullStage::frustum, CullStage::frustum | CullStage::occlusion}) {
      if (stages != CullStage::frustum && st != CullStructure::bvh && st != CullStructure::octree) continue;
      SCOPED_TRACE(std::string(to_string(st)) + (stages == CullStage::frustum ? " frustum" : " +occlusion"));
      CullerConfig cfg;
      cfg.structure = st;
      cfg.stages = stages;
      Culler culler = Culler::build(scene, cfg);
      std::vector<std::uint32_t> ids;
      for (const NodeId n : motion.nodes) ids.push_back(culler.object_of_node(n));
      CullContext ctx = culler.make_context();
      std::vector<CullReason> out(culler.object_count());
      const auto frame = [&](int f) {
        const std::vector<glm::mat4>& w = world[static_cast<std::size_t>(f % poses)];
        for (std::size_t k = 0; k < ids.size(); ++k) (void)culler.set_world(ids[k], w[k]);
        const UpdateStats us = culler.update();
        const CullStatus s = culler.cull(path_view(bounds, f), ctx, {out, {}});
        return std::pair<UpdateStats, CullStatus>{us, s};
      };
      // Two cycles of warm-up: loose-tree cells split where objects pass, the BVH may rebuild.
      for (int f = 0; f < 2 * poses; ++f) ASSERT_EQ(frame(f).second, CullStatus::ok);
      bool rebuilt = false;
      CullStatus status = CullStatus::ok;
      const std::size_t n = allocations_during([&] {
        for (int f = 2 * poses; f < 3 * poses; ++f) {
          const auto [us, s] = frame(f);
          rebuilt = rebuilt || us.rebuilt;
          if (s != CullStatus::ok) status = s;
        }
      });
      ASSERT_EQ(status, CullStatus::ok);
      ASSERT_FALSE(rebuilt) << "the measured frames must stay under the rebuild thresholds";
      EXPECT_EQ(n, 0u) << "moves allocated";
    }
  }
}

}  // namespace
}  // namespace cullkit
