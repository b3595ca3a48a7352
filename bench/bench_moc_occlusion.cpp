// Occlusion culling side by side with Intel's Masked Occlusion Culling (docs/peers.md).
//
// Per scene: 16 seeded random_views at 640x360. cullkit's Culler (frustum + occlusion, bvh,
// default OcclusionConfig) culls each view once in setup; that run gives the frustum survivors
// S (units: unclustered objects and the clusters of clustered objects whose reason is not
// `frustum`) and the occluders it drew. The Embree VisibilityOracle gives the units seen by some
// pixel, so H = survivors nobody sees. Then, for the same views, timed:
//   cullkit                   Culler::cull: CullStats frustum.ms + occlusion.ms
//   moc_same_occluders        MOC AVX2 at the culler's occlusion size: ClearBuffer, the
//                             occluder triangles cullkit drew (the inner polytopes of dense
//                             closed meshes first), TestRect of every survivor's box
//   moc_largest10             the largest 10% of survivors (projected rectangle) drawn, front
//                             to back, then every survivor tested (the table)
//   moc_all_survivors         every survivor front to back: TestRect, then drawn (the issue's
//                             "every survivor drawn as occluder")
//   occlusion_buffer_same_occluders  cullkit's OcclusionBuffer drawing cullkit's occluders and
//                             testing every survivor (box_visible), when it is built
// MOC's time includes projecting the boxes (the culler's occlusion.ms does too); it excludes the
// frustum stage, which the culler already did for it. The oracle runs once per scene in setup.
// Counters: share_H (hidden survivors culled / H), false_culls (culled units the oracle sees:
// MOC is not conservative, counted, never failed), the same at object level (_obj), H and
// culled-hidden totals (to pool scenes), survivors and occluders per view. Time = ms per view:
// an iteration is a pass over the 16 views and reports its time / 16 as manual time.
// Run: bin/cullkit_bench --benchmark_filter=MocOcclusion (add /City10k etc. to pick scenes).
#include <cullkit/culling/culler.hpp>
#include <cullkit/culling/frustum.hpp>
#include <cullkit/oracle/visibility_oracle.hpp>
#include <cullkit/raster/framebuffer.hpp>  // RasterStatus
#include <cullkit/raster/occlusion_buffer.hpp>
#include <cullkit/scene/inner_box.hpp>
#include <cullkit/scene/inner_polytope.hpp>
#include <cullkit/scene/mesh_generators.hpp>
#include <cullkit/scene/open_scene.hpp>

#include <benchmark/benchmark.h>
#include <nlohmann/json.hpp>

#include "bench_peers.hpp"
#include "test_data.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

namespace cullkit {
namespace {

constexpr std::size_t view_count = 16;
constexpr int view_width = 640, view_height = 360;

// One draw of an occluder unit: triangles `indices` of `positions` (model space) under the
// owning object's world matrix.
struct DrawRange {
  std::span<const glm::vec3> positions;
  std::span<const std::uint32_t> indices;
  std::span<const std::uint32_t> opposite;  // build_welded_opposite_vertices() table for `indices`
};

struct ViewRecord {
  View view;
  float near_w{0.0f};                           // clip w of the near plane
  std::vector<std::uint32_t> survivors;         // unit ids kept by the frustum stage
  std::vector<std::uint32_t> occluders;         // unit ids cullkit drew, in its draw order
  std::vector<std::uint32_t> inner_occluders;   // objects whose inner polytope the stage may draw
  std::vector<std::uint8_t> cullkit_culled;     // per survivor: cullkit's occlusion stage culled it
  std::vector<std::uint8_t> seen;               // per survivor: the oracle sees it
  std::vector<std::uint32_t> object_survivors;  // objects with a surviving unit
  std::vector<std::uint8_t> object_seen;        // per object survivor: the oracle sees it
};

// Units: unit u < objects is object u (meaningful when unclustered); unit objects + k is cluster k.
struct OcclusionScene {
  std::string error;  // non-empty: skip with this message
  std::unique_ptr<Scene> scene;
  std::unique_ptr<Culler> culler;
  std::size_t objects{0};
  std::vector<Aabb> unit_box;
  std::vector<std::uint32_t> unit_object;
  std::vector<std::uint32_t> unit_draw_begin;  // draws of unit u: [begin[u], begin[u + 1])
  std::vector<DrawRange> draws;
  std::vector<std::vector<std::uint32_t>> cluster_indices;  // per cluster: its triangles' indices
  std::vector<std::vector<std::uint32_t>> opposite_tables;  // per draw: adjacency (owned here)
  std::vector<glm::mat4> object_world;
  // Per mesh: the convex solid inside its largest closed primitive that the occlusion stage draws
  // for clustered objects (OcclusionConfig::inner_boxes), as triangles; empty when it has none.
  std::vector<Primitive> mesh_inner;
  std::vector<std::vector<std::uint32_t>> mesh_inner_opposite;
  std::vector<ViewRecord> views;
  int buffer_width{0}, buffer_height{0};
  std::uint64_t cullkit_occluder_units{0}, cullkit_occluder_triangles{0};
};

float near_plane_w(const View& v) {
  // The near plane is w = n for a perspective matrix; the normalised near plane's distance at
  // the eye is -n (as the culler's occlusion stage derives it).
  const PlaneSet planes = frustum_from_matrix(v.view_projection, v.depth);
  return -planes.distance(frustum_near_plane, v.eye);
}

// The occlusion stage's inner occluders (culling_units.cpp), found with the same public calls:
// for a clustered mesh, inner_polytope() of its largest closed primitive when
// build_convex_occluder() accepts it, else its inner_box(); as triangles, for MOC.
void build_inner_occluders(OcclusionScene& s) {
  const Culler& c = *s.culler;
  const Scene& scene = *s.scene;
  s.mesh_inner.assign(scene.meshes.size(), Primitive{});
  s.mesh_inner_opposite.assign(scene.meshes.size(), {});
  std::vector<char> clustered(scene.meshes.size(), 0);
  for (std::uint32_t o = 0; o < s.objects; ++o) {
    if (c.object_clusters(o).second > 0) clustered[std::size_t(scene.graph.mesh(c.object_node(o)))] = 1;
  }
  std::vector<glm::vec3> vertices;
  std::vector<std::uint32_t> planes;
  for (std::size_t m = 0; m < scene.meshes.size(); ++m) {
    if (!clustered[m]) continue;
    const Primitive* solid = nullptr;
    for (const Primitive& prim : scene.meshes[m].primitives) {
      if (prim.solid && (solid == nullptr || prim.triangle_count() > solid->triangle_count())) solid = &prim;
    }
    if (solid == nullptr) continue;
    Primitive& inner = s.mesh_inner[m];
    if (const auto polytope = inner_polytope(solid->positions, solid->indices);
        polytope && build_convex_occluder(polytope->positions, polytope->indices, vertices, planes)) {
      inner.positions = polytope->positions;
      inner.indices = polytope->indices;
    } else if (const auto box = inner_box(solid->positions, solid->indices)) {
      inner = make_box(glm::vec3(1.0f));
      for (glm::vec3& p : inner.positions)
        p = glm::mix(box->min, box->max, glm::greaterThan(p, glm::vec3(0.0f)));
    }
    auto& opp = s.mesh_inner_opposite[m];
    opp.resize(inner.indices.size());
    if (!build_welded_opposite_vertices(inner.positions, inner.indices, opp)) opp.clear();
  }
}

void build_units(OcclusionScene& s) {
  const Culler& c = *s.culler;
  const Scene& scene = *s.scene;
  s.objects = c.object_count();
  const std::size_t clusters = c.cluster_count();
  s.unit_box.resize(s.objects + clusters);
  s.unit_object.resize(s.objects + clusters);
  s.object_world.resize(s.objects);
  s.cluster_indices.assign(clusters, {});
  for (std::uint32_t o = 0; o < s.objects; ++o) {
    s.unit_box[o] = c.object_bounds(o);
    s.unit_object[o] = o;
    s.object_world[o] = scene.graph.world(c.object_node(o));
  }
  for (std::uint32_t k = 0; k < clusters; ++k) {
    s.unit_box[s.objects + k] = c.cluster(k).aabb;
    s.unit_object[s.objects + k] = c.cluster(k).object;
  }
  // Cluster triangle lists from the culler's triangle -> cluster map.
  for (std::uint32_t o = 0; o < s.objects; ++o) {
    if (c.object_clusters(o).second == 0) continue;
    const Mesh& mesh = scene.meshes[std::size_t(scene.graph.mesh(c.object_node(o)))];
    for (std::uint32_t p = 0; p < mesh.primitives.size(); ++p) {
      const Primitive& prim = mesh.primitives[p];
      for (std::uint32_t t = 0; t < prim.triangle_count(); ++t) {
        const std::uint32_t k = c.cluster_of_triangle(o, p, t);
        if (k >= clusters) continue;
        auto& list = s.cluster_indices[k];
        list.insert(list.end(), prim.indices.begin() + 3 * t, prim.indices.begin() + 3 * t + 3);
      }
    }
  }
  s.unit_draw_begin.assign(s.objects + clusters + 1, 0);
  std::vector<std::pair<std::span<const glm::vec3>, std::span<const std::uint32_t>>> ranges;
  for (std::uint32_t u = 0; u < s.objects + clusters; ++u) {
    s.unit_draw_begin[u] = std::uint32_t(ranges.size());
    const std::uint32_t o = s.unit_object[u];
    const Mesh& mesh = scene.meshes[std::size_t(scene.graph.mesh(c.object_node(o)))];
    if (u < s.objects) {
      for (const Primitive& p : mesh.primitives) ranges.emplace_back(p.positions, p.indices);
    } else {
      const ClusterInfo& ci = c.cluster(u - std::uint32_t(s.objects));
      ranges.emplace_back(mesh.primitives[ci.primitive].positions, s.cluster_indices[u - s.objects]);
    }
  }
  s.unit_draw_begin[s.objects + clusters] = std::uint32_t(ranges.size());
  s.opposite_tables.resize(ranges.size());
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    DrawRange d{ranges[i].first, ranges[i].second, {}};
    // Adjacency makes the OcclusionBuffer's coverage watertight across shared edges.
    auto& opp = s.opposite_tables[i];
    opp.resize(d.indices.size());
    if (build_welded_opposite_vertices(d.positions, d.indices, opp)) d.opposite = opp;
    s.draws.push_back(d);
  }
  build_inner_occluders(s);
}

// Every corner of `box` beyond the near plane (clip w > near_w).
bool beyond_near(const View& view, const Aabb& box, float near_w) {
  for (int i = 0; i < 8; ++i) {
    const glm::vec3 p((i & 1) ? box.max.x : box.min.x, (i & 2) ? box.max.y : box.min.y,
                      (i & 4) ? box.max.z : box.min.z);
    if (!((view.view_projection * glm::vec4(p, 1.0f)).w > near_w)) return false;
  }
  return true;
}

void build_views(OcclusionScene& s) {
  const Culler& c = *s.culler;
  RandomViewParams rp;
  rp.count = view_count;
  rp.seed = 1;
  rp.width = view_width;
  rp.height = view_height;
  const std::vector<View> views = random_views(*s.scene, rp);
  const VisibilityOracle oracle(*s.scene, c);
  VisibilityImage image;
  std::vector<std::uint8_t> seen_objects(s.objects), seen_clusters(c.cluster_count());
  std::vector<CullReason> objects(s.objects), clusters(c.cluster_count());
  CullContext ctx = c.make_context();
  for (const View& view : views) {
    ViewRecord r;
    r.view = view;
    r.near_w = near_plane_w(view);
    CullStats stats;
    if (c.cull(view, ctx, {objects, clusters}, &stats) != CullStatus::ok) continue;
    if (!oracle.render(view, image)) continue;
    oracle.visible_sets(image, seen_objects, seen_clusters);
    for (std::uint32_t o = 0; o < s.objects; ++o) {
      const auto [k0, kn] = c.object_clusters(o);
      bool any = false;
      if (kn == 0) {
        if (objects[o] != CullReason::frustum) {
          r.survivors.push_back(o);
          r.cullkit_culled.push_back(objects[o] == CullReason::occlusion);
          r.seen.push_back(seen_objects[o]);
          any = true;
        }
      } else {
        for (std::uint32_t k = k0; k < k0 + kn; ++k) {
          if (clusters[k] == CullReason::frustum) continue;
          r.survivors.push_back(std::uint32_t(s.objects) + k);
          r.cullkit_culled.push_back(clusters[k] == CullReason::occlusion);
          r.seen.push_back(seen_clusters[k]);
          any = true;
        }
      }
      if (any) {
        r.object_survivors.push_back(o);
        r.object_seen.push_back(seen_objects[o]);
        // The stage draws an inner occluder only for an object wholly beyond the near plane;
        // here every such surviving object gets it (at least what the stage drew).
        const std::size_t m = std::size_t(s.scene->graph.mesh(c.object_node(o)));
        if (kn > 0 && !s.mesh_inner[m].indices.empty() && beyond_near(view, c.object_bounds(o), r.near_w))
          r.inner_occluders.push_back(o);
      }
    }
    for (std::uint32_t o : ctx.occluder_objects()) r.occluders.push_back(o);
    for (std::uint32_t k : ctx.occluder_clusters()) r.occluders.push_back(std::uint32_t(s.objects) + k);
    s.cullkit_occluder_units += stats.occluders_drawn;
    s.cullkit_occluder_triangles += stats.occluder_triangles;
    s.views.push_back(std::move(r));
  }
}

const OcclusionScene& occlusion_scene(const std::string& spec) {
  static std::map<std::string, std::unique_ptr<OcclusionScene>> cache;
  auto& p = cache[spec];
  if (p) return *p;
  p = std::make_unique<OcclusionScene>();
  try {
    p->scene = std::make_unique<Scene>(open_scene(spec));
    CullerConfig cfg;
    cfg.stages = CullStage::frustum | CullStage::occlusion;
    cfg.structure = CullStructure::bvh;
    p->culler = std::make_unique<Culler>(Culler::build(*p->scene, cfg));
    p->buffer_width = p->culler->config().occlusion.width;
    p->buffer_height = p->culler->config().occlusion.height;
    build_units(*p);
    build_views(*p);
    if (p->views.empty()) p->error = "no valid view";
  } catch (const std::exception& e) {
    p->error = std::string("cannot set up ") + spec + ": " + e.what();
  }
  return *p;
}

// Results of one method over the views of a scene, at unit and object level.
struct Tally {
  std::uint64_t survivors{0}, hidden{0}, culled_hidden{0}, false_culls{0};
  std::uint64_t objects{0}, objects_hidden{0}, objects_culled_hidden{0}, objects_false_culls{0};
  std::uint64_t occluders{0}, occluder_triangles{0};
};

// Adds one view's per-survivor `culled` flags; an object counts as culled when every one of its
// surviving units is.
void tally_view(const OcclusionScene& s, const ViewRecord& r, const std::vector<std::uint8_t>& culled,
                Tally& t) {
  t.survivors += r.survivors.size();
  std::size_t j = 0;
  for (std::size_t i = 0; i < r.object_survivors.size(); ++i) {
    const std::uint32_t o = r.object_survivors[i];
    bool all_culled = true;
    for (; j < r.survivors.size() && s.unit_object[r.survivors[j]] == o; ++j) {
      const bool c = culled[j] != 0;
      all_culled = all_culled && c;
      if (!r.seen[j]) {
        ++t.hidden;
        t.culled_hidden += c;
      } else {
        t.false_culls += c;
      }
    }
    ++t.objects;
    if (!r.object_seen[i]) {
      ++t.objects_hidden;
      t.objects_culled_hidden += all_culled;
    } else {
      t.objects_false_culls += all_culled;
    }
  }
}

void report(benchmark::State& state, const OcclusionScene& s, const Tally& t) {
  const double views = double(s.views.size());
  auto share = [](std::uint64_t a, std::uint64_t b) { return b == 0 ? 1.0 : double(a) / double(b); };
  state.counters["share_H"] = share(t.culled_hidden, t.hidden);
  state.counters["H"] = double(t.hidden);
  state.counters["culled_H"] = double(t.culled_hidden);
  state.counters["false_culls"] = double(t.false_culls);
  state.counters["share_H_obj"] = share(t.objects_culled_hidden, t.objects_hidden);
  state.counters["H_obj"] = double(t.objects_hidden);
  state.counters["culled_H_obj"] = double(t.objects_culled_hidden);
  state.counters["false_culls_obj"] = double(t.objects_false_culls);
  state.counters["survivors"] = double(t.survivors) / views;
  state.counters["occluders"] = double(t.occluders) / views;
  state.counters["occluder_tris"] = double(t.occluder_triangles) / views;
  state.SetLabel(std::to_string(s.views.size()) + " views, buffer " + std::to_string(s.buffer_width) + "x" +
                 std::to_string(s.buffer_height));
}

void run_cullkit(benchmark::State& state, const OcclusionScene& s) {
  const Culler& c = *s.culler;
  CullContext ctx = c.make_context();
  std::vector<CullReason> objects(c.object_count()), clusters(c.cluster_count());
  // A context allocates on its first frame: one untimed pass first, as an engine's steady state.
  for (const ViewRecord& r : s.views) (void)c.cull(r.view, ctx, {objects, clusters});
  double total_ms = 0.0, passes = 0.0;
  for (auto _ : state) {
    double ms = 0.0;
    for (const ViewRecord& r : s.views) {
      CullStats stats;
      (void)c.cull(r.view, ctx, {objects, clusters}, &stats);
      benchmark::DoNotOptimize(objects.data());
      ms += stats.frustum.ms + stats.occlusion.ms;
      total_ms += stats.total_ms;
    }
    passes += 1.0;
    state.SetIterationTime(ms * 1e-3 / double(s.views.size()));
  }
  Tally t;
  for (const ViewRecord& r : s.views) tally_view(s, r, r.cullkit_culled, t);
  t.occluders = s.cullkit_occluder_units;
  t.occluder_triangles = s.cullkit_occluder_triangles;
  report(state, s, t);
  state.counters["cull_total_ms"] = total_ms / std::max(1.0, passes * double(s.views.size()));
}

// A survivor's box as MOC tests it: NDC rectangle, nearest clip w, clamped screen area.
struct BoxRect {
  float xmin, ymin, xmax, ymax, wmin, area;
  bool crosses_near;
};

enum class Method { moc_same, moc_largest10, moc_all, ob_same };

// Per-view scratch reused across views and passes (no allocation in the timed loop after the
// first pass).
struct MethodScratch {
  std::vector<BoxRect> rects;
  std::vector<std::uint32_t> order;
  std::vector<std::uint8_t> culled;
  std::uint64_t occluders{0}, occluder_triangles{0};
};

#if defined(CULLKIT_HAVE_MOC)
BoxRect project(const glm::mat4& vp, const Aabb& b, float near_w) {
  BoxRect r{1.0f, 1.0f, -1.0f, -1.0f, std::numeric_limits<float>::infinity(), 0.0f, false};
  for (int i = 0; i < 8; ++i) {
    const glm::vec3 p((i & 1) ? b.max.x : b.min.x, (i & 2) ? b.max.y : b.min.y, (i & 4) ? b.max.z : b.min.z);
    const glm::vec4 c = vp * glm::vec4(p, 1.0f);
    if (!(c.w > near_w)) {
      r.crosses_near = true;
      continue;
    }
    const float x = c.x / c.w, y = c.y / c.w;
    r.xmin = std::min(r.xmin, x);
    r.xmax = std::max(r.xmax, x);
    r.ymin = std::min(r.ymin, y);
    r.ymax = std::max(r.ymax, y);
    r.wmin = std::min(r.wmin, c.w);
  }
  if (r.crosses_near) {
    // Reaches the camera: never tested hidden, and as an occluder candidate it covers the view.
    r.wmin = near_w;
    r.area = 4.0f;
    return r;
  }
  const float w = std::min(r.xmax, 1.0f) - std::max(r.xmin, -1.0f);
  const float h = std::min(r.ymax, 1.0f) - std::max(r.ymin, -1.0f);
  r.area = (w > 0.0f && h > 0.0f) ? w * h : 0.0f;
  return r;
}

void moc_draw_unit(MaskedOcclusionCulling& moc, const OcclusionScene& s, std::uint32_t u, const glm::mat4& vp,
                   MethodScratch& m) {
  const glm::mat4 clip_from_model = vp * s.object_world[s.unit_object[u]];
  // Model-space float3 positions: MOC reads (x, y, "w") at offsets 0, 4, 8 and transforms them
  // with the column-major matrix to clip (x, y, w) (z is not used).
  const MaskedOcclusionCulling::VertexLayout layout(12, 4, 8);
  for (std::uint32_t d = s.unit_draw_begin[u]; d < s.unit_draw_begin[u + 1]; ++d) {
    const DrawRange& r = s.draws[d];
    const int n = int(r.indices.size() / 3);
    if (n == 0) continue;
    moc.RenderTriangles(&r.positions[0].x, r.indices.data(), n, &clip_from_model[0][0],
                        MaskedOcclusionCulling::BACKFACE_NONE, MaskedOcclusionCulling::CLIP_PLANE_ALL,
                        layout);
    m.occluder_triangles += std::uint64_t(n);
  }
  ++m.occluders;
}

// Object o's inner occluder (its mesh's, under its world matrix), as MOC triangles.
void moc_draw_inner(MaskedOcclusionCulling& moc, const OcclusionScene& s, std::uint32_t o,
                    const glm::mat4& vp, MethodScratch& m) {
  const Primitive& inner = s.mesh_inner[std::size_t(s.scene->graph.mesh(s.culler->object_node(o)))];
  const glm::mat4 clip_from_model = vp * s.object_world[o];
  const int n = int(inner.indices.size() / 3);
  moc.RenderTriangles(&inner.positions[0].x, inner.indices.data(), n, &clip_from_model[0][0],
                      MaskedOcclusionCulling::BACKFACE_NONE, MaskedOcclusionCulling::CLIP_PLANE_ALL,
                      MaskedOcclusionCulling::VertexLayout(12, 4, 8));
  m.occluder_triangles += std::uint64_t(n);
  ++m.occluders;
}

bool moc_hidden(const MaskedOcclusionCulling& moc, const BoxRect& r) {
  if (r.crosses_near) return false;
  return moc.TestRect(r.xmin, r.ymin, r.xmax, r.ymax, r.wmin) == MaskedOcclusionCulling::OCCLUDED;
}

void moc_view(MaskedOcclusionCulling& moc, const OcclusionScene& s, const ViewRecord& v, Method method,
              MethodScratch& m) {
  const glm::mat4& vp = v.view.view_projection;
  moc.SetNearClipPlane(v.near_w);
  moc.ClearBuffer();
  const std::size_t n = v.survivors.size();
  m.rects.resize(n);
  m.culled.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) m.rects[i] = project(vp, s.unit_box[v.survivors[i]], v.near_w);
  if (method == Method::moc_same) {
    for (std::uint32_t o : v.inner_occluders) moc_draw_inner(moc, s, o, vp, m);
    for (std::uint32_t u : v.occluders) moc_draw_unit(moc, s, u, vp, m);
    for (std::size_t i = 0; i < n; ++i) m.culled[i] = moc_hidden(moc, m.rects[i]);
    return;
  }
  m.order.resize(n);
  std::iota(m.order.begin(), m.order.end(), 0u);
  auto nearer = [&](std::uint32_t a, std::uint32_t b) {
    return m.rects[a].wmin < m.rects[b].wmin || (m.rects[a].wmin == m.rects[b].wmin && a < b);
  };
  if (method == Method::moc_largest10) {
    const std::size_t k = std::min(n, (n + 9) / 10);
    std::nth_element(m.order.begin(), m.order.begin() + std::ptrdiff_t(k), m.order.end(),
                     [&](std::uint32_t a, std::uint32_t b) {
                       return m.rects[a].area > m.rects[b].area ||
                              (m.rects[a].area == m.rects[b].area && a < b);
                     });
    std::sort(m.order.begin(), m.order.begin() + std::ptrdiff_t(k), nearer);
    for (std::size_t i = 0; i < k; ++i) moc_draw_unit(moc, s, v.survivors[m.order[i]], vp, m);
    for (std::size_t i = 0; i < n; ++i) m.culled[i] = moc_hidden(moc, m.rects[i]);
    return;
  }
  // moc_all: front to back, each survivor tested against what is in front of it, then drawn.
  std::sort(m.order.begin(), m.order.end(), nearer);
  for (std::uint32_t i : m.order) {
    m.culled[i] = moc_hidden(moc, m.rects[i]);
    moc_draw_unit(moc, s, v.survivors[i], vp, m);
  }
}
#endif

void ob_view(OcclusionBuffer& ob, const OcclusionScene& s, const ViewRecord& v, MethodScratch& m) {
  const glm::mat4& vp = v.view.view_projection;
  const std::size_t n = v.survivors.size();
  m.culled.assign(n, 0);
  if (ob.begin(v.near_w) != RasterStatus::ok) return;
  for (std::uint32_t o : v.inner_occluders) {
    const std::size_t mesh = std::size_t(s.scene->graph.mesh(s.culler->object_node(o)));
    const Primitive& inner = s.mesh_inner[mesh];
    (void)ob.draw(vp * s.object_world[o], inner.positions, inner.indices, s.mesh_inner_opposite[mesh]);
    m.occluder_triangles += inner.indices.size() / 3;
    ++m.occluders;
  }
  for (std::uint32_t u : v.occluders) {
    const glm::mat4 clip_from_model = vp * s.object_world[s.unit_object[u]];
    for (std::uint32_t d = s.unit_draw_begin[u]; d < s.unit_draw_begin[u + 1]; ++d) {
      const DrawRange& r = s.draws[d];
      (void)ob.draw(clip_from_model, r.positions, r.indices, r.opposite);
      m.occluder_triangles += r.indices.size() / 3;
    }
    ++m.occluders;
  }
  for (std::size_t i = 0; i < n; ++i) m.culled[i] = !ob.box_visible(vp, s.unit_box[v.survivors[i]]);
}

void run_method(benchmark::State& state, const OcclusionScene& s, Method method) {
#if defined(CULLKIT_HAVE_MOC)
  bench::MocPtr moc;
  if (method != Method::ob_same) {
    moc = bench::make_moc_avx2();
    moc->SetResolution(unsigned(s.buffer_width), unsigned(s.buffer_height));
  }
#else
  if (method != Method::ob_same) {
    state.SkipWithError(bench::moc_absent_message);
    return;
  }
#endif
  OcclusionBuffer ob;
  if (method == Method::ob_same && ob.resize(s.buffer_width, s.buffer_height) != RasterStatus::ok) {
    state.SkipWithError("OcclusionBuffer::resize failed");
    return;
  }
  MethodScratch m;
  auto run_view = [&](const ViewRecord& v) {
    (void)v;  // unused when neither MOC nor the OcclusionBuffer is built
    m.occluders = m.occluder_triangles = 0;
#if defined(CULLKIT_HAVE_MOC)
    if (method != Method::ob_same) moc_view(*moc, s, v, method, m);
#endif
    if (method == Method::ob_same) ob_view(ob, s, v, m);
  };
  // Results are the same every pass: tally one untimed pass, which also sizes the scratch.
  Tally t;
  for (const ViewRecord& v : s.views) {
    run_view(v);
    tally_view(s, v, m.culled, t);
    t.occluders += m.occluders;
    t.occluder_triangles += m.occluder_triangles;
  }
  for (auto _ : state) {
    double seconds = 0.0;
    for (const ViewRecord& v : s.views) {
      const auto t0 = std::chrono::steady_clock::now();
      run_view(v);
      seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      benchmark::DoNotOptimize(m.culled.data());
    }
    state.SetIterationTime(seconds / double(s.views.size()));
  }
  report(state, s, t);
#if defined(CULLKIT_HAVE_MOC)
  if (moc)
    state.SetLabel(std::string(bench::moc_implementation_name(*moc)) + ", " + std::to_string(s.views.size()) +
                   " views, buffer " + std::to_string(s.buffer_width) + "x" +
                   std::to_string(s.buffer_height));
#endif
}

enum class Runner { cullkit, moc_same, moc_largest10, moc_all, ob_same };

void BM_MocOcclusion(benchmark::State& state, std::string spec, Runner runner) {
  const OcclusionScene& s = occlusion_scene(spec);
  if (!s.error.empty()) {
    state.SkipWithError(s.error.c_str());
    return;
  }
  switch (runner) {
    case Runner::cullkit:
      run_cullkit(state, s);
      break;
    case Runner::moc_same:
      run_method(state, s, Method::moc_same);
      break;
    case Runner::moc_largest10:
      run_method(state, s, Method::moc_largest10);
      break;
    case Runner::moc_all:
      run_method(state, s, Method::moc_all);
      break;
    case Runner::ob_same:
      run_method(state, s, Method::ob_same);
      break;
  }
}

void BM_MocOcclusionSkipped(benchmark::State& state) {
  state.SkipWithError("shared scenes not found (set CULLKIT_DATA or place them at ../shared/scenes)");
}

void register_scene(const std::string& name, const std::string& spec) {
  static const std::pair<Runner, const char*> runners[] = {
      {Runner::cullkit, "cullkit"},
      {Runner::moc_same, "moc_same_occluders"},
      {Runner::moc_largest10, "moc_largest10"},
      {Runner::moc_all, "moc_all_survivors"},
      {Runner::ob_same, "occlusion_buffer_same_occluders"},
  };
  for (const auto& [runner, label] : runners) {
    const std::string full = "BM_MocOcclusion/" + name + "/" + label;
    // An iteration is a pass over every view (exact per-view means); the manual time is per
    // view, so MinTime(0.05) is about 16 x 0.05 s of work per benchmark.
    benchmark::RegisterBenchmark(full.c_str(), BM_MocOcclusion, spec, runner)
        ->Unit(benchmark::kMillisecond)
        ->UseManualTime()
        ->MinTime(0.05);
  }
}

const bool registered = [] {
  register_scene("City10k", "gen:city:n=10000,seed=1");
  register_scene("City100k", "gen:city:n=100000,seed=1");
  register_scene("Rooms2k", "gen:rooms:n=2000,seed=1");
  // Every shared glTF scene of the manifest; a missing file skips its benchmarks when run.
  const auto dir = test::shared_data_dir();
  std::ifstream mf;
  if (dir) mf.open(*dir / "scenes" / "manifest.json");
  if (!mf) {
    benchmark::RegisterBenchmark("BM_MocOcclusion/shared_scenes", BM_MocOcclusionSkipped);
    return true;
  }
  try {
    for (const auto& e : nlohmann::json::parse(mf)) {
      if (e.value("split", "") != "shared") continue;
      const std::string name = e["name"].get<std::string>();
      register_scene(name, (*dir / "scenes" / name / e["main"].get<std::string>()).string());
    }
  } catch (const std::exception&) {
    benchmark::RegisterBenchmark("BM_MocOcclusion/shared_scenes", BM_MocOcclusionSkipped);
  }
  return true;
}();

}  // namespace
}  // namespace cullkit
