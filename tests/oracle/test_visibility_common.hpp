#pragma once
// Shared sweep for the visibility tests: seeded random views of a scene, the Embree oracle once
// per view, then every culler configuration on that view; asserts zero false culls (objects and
// clusters) and prints tightness per configuration.
#include <cullkit/culling/culler.hpp>
#include <cullkit/oracle/visibility_oracle.hpp>
#include <cullkit/scene/open_scene.hpp>
#include <cullkit/scene/scene.hpp>

#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "test_data.hpp"

namespace cullkit::test {

/// One configuration of a sweep.
struct SweepCase {
  std::string label;
  CullerConfig config;
};

/// The standard matrix: every structure available and every stage, alone and combined.
inline std::vector<SweepCase> standard_cases(bool with_portals) {
  std::vector<SweepCase> cases;
  auto add = [&](std::string label, CullStage stages, CullStructure structure,
                 GraphVolume vol = GraphVolume::aabb) {
    CullerConfig c;
    c.stages = stages;
    c.structure = structure;
    c.graph_volume = vol;
    cases.push_back({std::move(label), c});
  };
  add("frustum/flat", CullStage::frustum, CullStructure::flat);
  add("frustum/graph-aabb", CullStage::frustum, CullStructure::graph, GraphVolume::aabb);
  add("frustum+backface/graph-sphere", CullStage::frustum | CullStage::backface, CullStructure::graph,
      GraphVolume::sphere);
  add("frustum/graph-obb", CullStage::frustum, CullStructure::graph, GraphVolume::obb);
  add("frustum/bvh", CullStage::frustum, CullStructure::bvh);
  add("frustum+backface/bvh", CullStage::frustum | CullStage::backface, CullStructure::bvh);
  // Hierarchical occlusion; then the same after portal and backface.
  add("frustum+occlusion/bvh", CullStage::frustum | CullStage::occlusion, CullStructure::bvh);
  add("all/bvh", CullStage::all, CullStructure::bvh);
  add("occlusion/flat", CullStage::occlusion, CullStructure::flat);
  // Hierarchical occlusion on the other trees (front-to-back visitor walk).
  add("frustum+occlusion/octree", CullStage::frustum | CullStage::occlusion, CullStructure::octree);
  add("all/quadtree", CullStage::all, CullStructure::quadtree);
  add("frustum+occlusion/kdtree", CullStage::frustum | CullStage::occlusion, CullStructure::kdtree);
  add("frustum+occlusion/bsp", CullStage::frustum | CullStage::occlusion, CullStructure::bsp);
  add("all/graph-aabb", CullStage::all, CullStructure::graph);
  if (with_portals) {
    add("portal+frustum/flat", CullStage::portal | CullStage::frustum, CullStructure::flat);
    add("portal/bvh", CullStage::portal, CullStructure::bvh);
  }
  return cases;
}

/// Totals of one case over a sweep.
struct SweepTotals {
  std::uint64_t views{0}, objects{0}, oracle_visible{0}, kept{0}, false_culls{0}, cluster_false_culls{0};
};

/// Runs `views` seeded views of `scene` through every case; returns the number of view-case runs.
inline std::size_t run_sweep(const std::string& name, const Scene& scene, const std::vector<SweepCase>& cases,
                             std::size_t views, std::uint64_t seed, int width = 64, int height = 48) {
  std::vector<Culler> cullers;
  for (const SweepCase& c : cases) cullers.push_back(Culler::build(scene, c.config));
  std::vector<CullContext> contexts;
  for (const Culler& c : cullers) contexts.push_back(c.make_context());
  const VisibilityOracle oracle(scene, cullers.front());
  RandomViewParams rp;
  rp.count = views;
  rp.seed = seed;
  rp.width = width;
  rp.height = height;
  const std::vector<View> vs = random_views(scene, rp);
  std::vector<SweepTotals> totals(cases.size());
  const std::size_t n = cullers.front().object_count();
  std::vector<CullReason> objects(n);
  std::vector<CullReason> clusters(cullers.front().cluster_count());
  VisibilityImage image;
  std::size_t runs = 0;
  for (std::size_t v = 0; v < vs.size(); ++v) {
    EXPECT_TRUE(oracle.render(vs[v], image));
    for (std::size_t c = 0; c < cases.size(); ++c) {
      CullStats stats;
      const CullStatus st = cullers[c].cull(vs[v], contexts[c], {objects, clusters}, &stats);
      EXPECT_EQ(st, CullStatus::ok) << to_string(st);
      const VisibilityComparison cmp = oracle.compare(image, {objects, clusters});
      SweepTotals& t = totals[c];
      ++t.views;
      t.objects += cmp.objects;
      t.oracle_visible += cmp.oracle_visible;
      t.kept += cmp.kept;
      t.false_culls += cmp.false_culls;
      t.cluster_false_culls += cmp.cluster_false_culls;
      EXPECT_EQ(cmp.false_culls, 0u) << name << " " << cases[c].label << " view " << v
                                     << ": false culls (frustum " << cmp.false_culls_by_reason[1]
                                     << ", portal " << cmp.false_culls_by_reason[2] << ", backface "
                                     << cmp.false_culls_by_reason[3] << ", occlusion "
                                     << cmp.false_culls_by_reason[4] << ")";
      EXPECT_EQ(cmp.cluster_false_culls, 0u)
          << name << " " << cases[c].label << " view " << v << ": cluster false culls";
      EXPECT_EQ(stats.objects_visible, cmp.kept);
      ++runs;
    }
  }
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const SweepTotals& t = totals[c];
    const double invisible = static_cast<double>(t.objects - t.oracle_visible);
    const double tight = invisible > 0 ? static_cast<double>(t.objects - t.kept) / invisible : 1.0;
    std::printf(
        "[tightness] %-28s %-32s views %3llu objects/view %7.0f visible %6.1f kept %7.1f tightness %.3f\n",
        name.c_str(), cases[c].label.c_str(), static_cast<unsigned long long>(t.views),
        static_cast<double>(t.objects) / static_cast<double>(t.views),
        static_cast<double>(t.oracle_visible) / static_cast<double>(t.views),
        static_cast<double>(t.kept) / static_cast<double>(t.views), tight);
  }
  return runs;
}

}  // namespace cullkit::test
