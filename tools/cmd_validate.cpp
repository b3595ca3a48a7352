// `cullkit validate SCENE --views N --seed S --size WxH --cull STAGES [--structure NAME] [--json]`:
// runs the culler and the Embree visibility oracle on N seeded random views and reports, per view
// and in total, oracle_visible, kept, false_culls (visible by the oracle but culled), tightness
// (culled / (objects - oracle_visible)), times, and the occlusion share (occlusion_meter.hpp:
// frustum survivors, hidden survivors, occlusion culled, at object and cluster level). Exit 1
// when any false cull occurs.
#include <cullkit/culling/culler.hpp>
#include <cullkit/oracle/occlusion_meter.hpp>
#include <cullkit/oracle/visibility_oracle.hpp>
#include <cullkit/scene/scene_generators.hpp>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli_common.hpp"
#include "commands.hpp"

namespace cullkit::cli {
namespace {

struct ValidateOptions {
  std::string scene;
  std::size_t views{16};
  std::uint64_t seed{1};
  std::string size{"128x96"};
  std::string cull{"frustum"};
  std::string structure{"bvh"};
  bool json{false};
};

CullStage parse_stages(const std::string& text) {
  CullStage stages = CullStage::none;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item == "frustum") {
      stages = stages | CullStage::frustum;
    } else if (item == "backface") {
      stages = stages | CullStage::backface;
    } else if (item == "portal") {
      stages = stages | CullStage::portal;
    } else if (item == "occlusion") {
      stages = stages | CullStage::occlusion;
    } else {
      throw CLI::ValidationError("--cull",
                                 "unknown stage '" + item + "' (use frustum,backface,portal,occlusion)");
    }
  }
  if (stages == CullStage::none) throw CLI::ValidationError("--cull", "no stage given");
  return stages;
}

// The share as JSON: null when there was nothing hidden to cull.
nlohmann::json share_json(const OcclusionShare& s) {
  return s.hidden_survivors == 0 ? nlohmann::json(nullptr) : nlohmann::json(s.share());
}

// Adds one level's four fields (prefix "" for objects, "cluster_" for clusters).
void add_share_fields(nlohmann::json& j, const std::string& prefix, const OcclusionShare& s) {
  j[prefix + "frustum_survivors"] = s.frustum_survivors;
  j[prefix + "hidden_survivors"] = s.hidden_survivors;
  j[prefix + "occlusion_culled"] = s.occlusion_culled;
  j[prefix + "occlusion_share"] = share_json(s);
}

// "occlusion_share 0.460 (123/267)", or "n/a (0/0)" when nothing was hidden.
std::string share_text(const OcclusionShare& s) {
  char buf[96];
  if (s.hidden_survivors == 0) {
    std::snprintf(buf, sizeof buf, "n/a (%llu/0)", static_cast<unsigned long long>(s.occlusion_culled));
  } else {
    std::snprintf(buf, sizeof buf, "%.3f (%llu/%llu)", s.share(),
                  static_cast<unsigned long long>(s.occlusion_culled),
                  static_cast<unsigned long long>(s.hidden_survivors));
  }
  return buf;
}

double tightness(std::uint64_t objects, std::uint64_t visible, std::uint64_t kept) {
  const std::uint64_t invisible = objects - visible;
  return invisible == 0 ? 1.0 : static_cast<double>(objects - kept) / static_cast<double>(invisible);
}

int run_validate(const ValidateOptions& o) {
  ImageSize size;
  CullerConfig config;
  try {
    size = parse_size(o.size);
    config.stages = parse_stages(o.cull);
  } catch (const CLI::ValidationError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;  // usage
  }
  if (!parse_structure(o.structure.c_str(), config.structure) || config.structure == CullStructure::flat) {
    if (o.structure != "flat") {
      std::fprintf(stderr,
                   "error: --structure must be one of octree,quadtree,kdtree,bsp,bvh,graph (got '%s')\n",
                   o.structure.c_str());
      return 2;
    }
  }
  const Scene scene = open_scene(o.scene);
  Culler culler = [&] {
    try {
      return Culler::build(scene, config);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string("cannot build the culler: ") + e.what());
    }
  }();
  CullContext context = culler.make_context();
  const VisibilityOracle oracle(scene, culler);
  OcclusionMeter meter(scene, culler);
  OcclusionAccounting t_share;
  RandomViewParams rp;
  rp.count = o.views;
  rp.seed = o.seed;
  rp.width = size.width;
  rp.height = size.height;
  const std::vector<View> views = random_views(scene, rp);
  std::vector<CullReason> objects(culler.object_count()), clusters(culler.cluster_count());
  VisibilityImage image;
  nlohmann::json per_view = nlohmann::json::array();
  std::uint64_t t_visible = 0, t_kept = 0, t_false = 0, t_objects = 0;
  std::vector<double> cull_ms;
  for (std::size_t v = 0; v < views.size(); ++v) {
    CullStats stats;
    const CullStatus status = culler.cull(views[v], context, {objects, clusters}, &stats);
    if (status != CullStatus::ok) {
      std::fprintf(stderr, "error: view %zu: %s\n", v, to_string(status));
      return 1;
    }
    const auto t0 = std::chrono::steady_clock::now();
    (void)oracle.render(views[v], image);
    const double oracle_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const VisibilityComparison cmp = oracle.compare(image, {objects, clusters});
    const OcclusionAccounting share = meter.measure(views[v], oracle, image, {objects, clusters});
    t_share.objects += share.objects;
    t_share.clusters += share.clusters;
    t_objects += cmp.objects;
    t_visible += cmp.oracle_visible;
    t_kept += cmp.kept;
    t_false += cmp.false_culls + cmp.cluster_false_culls;
    cull_ms.push_back(stats.total_ms);
    nlohmann::json record = {{"view", v},
                             {"oracle_visible", cmp.oracle_visible},
                             {"kept", cmp.kept},
                             {"false_culls", cmp.false_culls},
                             {"cluster_false_culls", cmp.cluster_false_culls},
                             {"tightness", cmp.tightness()},
                             {"cull_ms", stats.total_ms},
                             {"oracle_ms", oracle_ms},
                             {"culled_by",
                              {{"frustum", stats.frustum.objects_culled},
                               {"portal", stats.portal.objects_culled},
                               {"backface", stats.backface.objects_culled},
                               {"occlusion", stats.occlusion.objects_culled}}}};
    add_share_fields(record, "", share.objects);
    add_share_fields(record, "cluster_", share.clusters);
    per_view.push_back(std::move(record));
    if (!o.json) {
      std::printf(
          "view %3zu  oracle_visible %7llu  kept %7llu  false_culls %llu  tightness %.3f  cull %.3f ms  "
          "occlusion_share %s%s%s\n",
          v, static_cast<unsigned long long>(cmp.oracle_visible), static_cast<unsigned long long>(cmp.kept),
          static_cast<unsigned long long>(cmp.false_culls + cmp.cluster_false_culls), cmp.tightness(),
          stats.total_ms, share_text(share.objects).c_str(), culler.cluster_count() > 0 ? "  clusters " : "",
          culler.cluster_count() > 0 ? share_text(share.clusters).c_str() : "");
    }
  }
  double median = 0.0;
  if (!cull_ms.empty()) {
    std::sort(cull_ms.begin(), cull_ms.end());
    median = cull_ms[cull_ms.size() / 2];
  }
  const double tight = tightness(t_objects, t_visible, t_kept);
  if (o.json) {
    nlohmann::json total = {{"views", views.size()},       {"objects", culler.object_count()},
                            {"oracle_visible", t_visible}, {"kept", t_kept},
                            {"false_culls", t_false},      {"tightness", tight},
                            {"cull_ms_median", median}};
    add_share_fields(total, "", t_share.objects);
    add_share_fields(total, "cluster_", t_share.clusters);
    print_json({{"per_view", per_view}, {"total", total}});
  } else {
    std::printf(
        "total: views %zu  objects %zu  oracle_visible %llu  kept %llu  false_culls %llu  tightness %.3f  "
        "cull_ms_median %.3f  occlusion_share %s%s%s\n",
        views.size(), culler.object_count(), static_cast<unsigned long long>(t_visible),
        static_cast<unsigned long long>(t_kept), static_cast<unsigned long long>(t_false), tight, median,
        share_text(t_share.objects).c_str(), culler.cluster_count() > 0 ? "  clusters " : "",
        culler.cluster_count() > 0 ? share_text(t_share.clusters).c_str() : "");
  }
  return t_false == 0 ? 0 : 1;
}

}  // namespace

CommandRunner add_validate_command(CLI::App& root) {
  auto opts = std::make_shared<ValidateOptions>();
  CLI::App* sub =
      root.add_subcommand("validate", "Cull seeded random views and check them against the Embree oracle");
  sub->add_option("scene", opts->scene, "glTF file or gen:NAME:key=value,...")->required();
  sub->add_option("--views", opts->views, "Number of random views")->check(CLI::Range(1, 100000));
  sub->add_option("--seed", opts->seed, "PRNG seed");
  sub->add_option("--size", opts->size, "Image size WxH (oracle and viewport)");
  sub->add_option("--cull", opts->cull, "Stages: comma list of frustum,backface,portal,occlusion");
  sub->add_option("--structure", opts->structure, "octree|quadtree|kdtree|bsp|bvh|graph (or flat)");
  sub->add_flag("--json", opts->json, "JSON output");
  return [opts] { return run_validate(*opts); };
}

}  // namespace cullkit::cli
