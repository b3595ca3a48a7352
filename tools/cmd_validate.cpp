// `cullkit validate SCENE --views N --seed S --size WxH --cull STAGES [--structure NAME] [--camera C]
// [--json]`: runs the culler and the Embree visibility oracle on N seeded random views (or one --camera) and
// reports, per view and in total, oracle_visible, kept, false_culls (visible by the oracle but culled),
// tightness (culled / (objects - oracle_visible)), times, and the occlusion share (occlusion_meter.hpp:
// frustum survivors, hidden survivors, occlusion culled, at object and cluster level). Exit 1
// when any false cull occurs. With --animate START:END:STEPS every view is checked at each of STEPS
// animation times: the scene is posed (its glTF animations, or a generated scene's motion,
// gen:...,moving=F), the culler follows through the engine object API (set_world() + update();
// rebuilt instead when meshes deform: skins, morph targets) and the oracle's geometry is updated
// per frame (EmbreeScene::update()).
#include <cullkit/culling/culler.hpp>
#include <cullkit/oracle/occlusion_meter.hpp>
#include <cullkit/oracle/visibility_oracle.hpp>
#include <cullkit/scene/scene_generators.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "animate_spec.hpp"
#include "cli_common.hpp"
#include "commands.hpp"
#include "gltf_node_map.hpp"
#include "path_io.hpp"
#include "scene_player.hpp"
#include "scene_source.hpp"
#include "view_camera.hpp"

namespace cullkit::cli {
namespace {

struct ValidateOptions {
  std::string scene;
  std::string views{"16"};  // strict whole numbers (cli_parse.hpp)
  std::string seed{"1"};
  std::string size{"128x96"};
  std::string cull{"frustum"};
  std::string structure{"bvh"};
  std::string camera;       // one scene or explicit camera instead of the random views
  std::string animate;      // START:END:STEPS ("" = the rest pose only)
  bool views_given{false};  // --views or --seed given (they contradict --camera)
  bool json{false};
};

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

// One view and what an independent renderer needs to reproduce it.
struct ViewRecord {
  View view;                 // culled and rendered by the oracle
  glm::vec3 target{0.0f};    // eye + unit forward
  glm::vec3 up{0.0f};        // camera +y in world space
  float fovy_degrees{0.0f};  // 0 for an orthographic camera
  float near_plane{0.0f};    // world units
  float far_plane{0.0f};     // +inf for an infinite far plane
};

nlohmann::json vec_json(const glm::vec3& v) {
  return nlohmann::json::array({v.x, v.y, v.z});
}

nlohmann::json camera_json(const ViewRecord& r) {
  nlohmann::json vp = nlohmann::json::array();
  for (int c = 0; c < 4; ++c) {
    for (int k = 0; k < 4; ++k) vp.push_back(r.view.view_projection[c][k]);
  }
  return {{"eye", vec_json(r.view.eye)},
          {"target", vec_json(r.target)},
          {"up", vec_json(r.up)},
          {"fovy_deg", r.fovy_degrees},
          {"near", r.near_plane},
          {"far", std::isfinite(r.far_plane) ? nlohmann::json(r.far_plane) : nlohmann::json(nullptr)},
          {"size", {r.view.width, r.view.height}},
          {"depth", r.view.depth == DepthConvention::standard ? "standard" : "reversed"},
          {"view_projection", vp}};
}

// Sorted, distinct glTF node indices of the objects whose flag is set (null without a map).
nlohmann::json node_list(const Culler& culler, const GltfNodeMap& nodes,
                         const std::vector<std::uint8_t>& flags) {
  if (!nodes.available()) return nullptr;
  std::vector<std::int64_t> out;
  for (std::uint32_t i = 0; i < flags.size(); ++i) {
    if (flags[i] != 0) out.push_back(nodes.node_index(culler.object_node(i)));
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

int run_validate(const ValidateOptions& o) {
  ImageSize size;
  CullerConfig config;
  RandomViewParams rp;
  CameraChoice choice;
  AnimateSpec anim;
  const bool animating = !o.animate.empty();
  try {
    if (animating) anim = parse_animate_spec(o.animate);
    size = parse_size(o.size);
    config.stages = parse_stages(o.cull);
    config.structure = parse_structure_name(o.structure, "validate");
    rp.count = static_cast<std::size_t>(parse_whole(o.views, "--views", 1, 100000));
    rp.seed = parse_whole(o.seed, "--seed", 0, std::numeric_limits<std::uint64_t>::max());
    choice = parse_camera_choice(o.camera);
    if (choice.kind != CameraChoice::Kind::default_view && o.views_given) {
      throw CLI::ValidationError("--camera", "culls one camera: --views and --seed do not apply");
    }
  } catch (const CLI::ValidationError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;  // usage
  }
  Scene scene = open_scene_source(o.scene);
  const ScenePlayer player(scene, o.scene);
  if (animating) player.play(scene, anim.time(0));
  const auto build_culler = [&] {
    try {
      return Culler::build(scene, config);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string("cannot build the culler: ") + e.what());
    }
  };
  Culler culler = build_culler();
  CullContext context = culler.make_context();
  VisibilityOracle oracle(scene, culler);
  auto meter = std::make_unique<OcclusionMeter>(scene, culler);
  const GltfNodeMap nodes(o.scene, scene);
  OcclusionAccounting t_share;
  rp.width = size.width;
  rp.height = size.height;
  std::vector<ViewRecord> records;
  if (choice.kind != CameraChoice::Kind::default_view) {
    ViewCamera vc;
    try {
      vc = resolve_camera(choice, CameraSpec{}, o.scene, scene, scene_bounds(scene),
                          static_cast<float>(size.width) / static_cast<float>(size.height));
    } catch (const CLI::ValidationError& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      return 2;
    }
    ViewRecord r;
    r.view = make_view(vc.camera.view(), vc.camera.projection(), size.width, size.height,
                       vc.camera.depth_convention());
    r.target = vc.pose.target;
    r.up = vc.pose.up;
    r.fovy_degrees = vc.pose.fovy_degrees;
    r.near_plane = vc.camera.near_distance();
    r.far_plane = vc.camera.far_distance();
    records.push_back(r);
  } else {
    for (const RandomView& v : random_view_records(scene, rp)) {
      ViewRecord r;
      r.view = v.view;
      r.target = v.view.eye + v.direction;
      // Row 1 of a symmetric perspective's P * V is cot(fovy / 2) times the camera's up axis.
      const glm::mat4& m = v.view.view_projection;
      const glm::vec3 row1(m[0][1], m[1][1], m[2][1]);
      r.up = glm::normalize(row1);
      r.fovy_degrees = 2.0f * std::atan(1.0f / glm::length(row1)) * 180.0f / std::numbers::pi_v<float>;
      r.near_plane = v.near_plane;
      r.far_plane = v.far_plane;
      records.push_back(r);
    }
  }
  std::vector<View> views;
  for (const ViewRecord& r : records) views.push_back(r.view);
  std::vector<std::uint8_t> seen(culler.object_count()), kept(culler.object_count());
  std::vector<CullReason> objects(culler.object_count()), clusters(culler.cluster_count());
  VisibilityImage image;
  nlohmann::json per_view = nlohmann::json::array();
  std::uint64_t t_visible = 0, t_kept = 0, t_false = 0, t_objects = 0;
  std::vector<double> cull_ms;
  const std::uint32_t frames = animating ? anim.steps : 1;
  for (std::uint32_t frame = 0; frame < frames; ++frame) {
    const double time = animating ? anim.time(frame) : 0.0;
    if (frame > 0) {
      // The scene moves: pose it, let the culler follow (the object API; a rebuild when meshes
      // deform), refit the oracle's geometry to it.
      player.play(scene, time);
      if (player.deforms()) {
        culler = build_culler();
        context = culler.make_context();
      } else {
        (void)follow_scene(scene, culler);
      }
      oracle.update(culler);
      meter = std::make_unique<OcclusionMeter>(scene, culler);
      seen.assign(culler.object_count(), 0);
      kept.assign(culler.object_count(), 0);
      objects.assign(culler.object_count(), CullReason::visible);
      clusters.assign(culler.cluster_count(), CullReason::visible);
    }
    for (std::size_t v = 0; v < views.size(); ++v) {
      CullStats stats;
      const CullStatus status = culler.cull(views[v], context, {objects, clusters}, &stats);
      if (status != CullStatus::ok) {
        std::fprintf(stderr, "error: frame %u view %zu: %s\n", frame, v, to_string(status));
        return 1;
      }
      const auto t0 = std::chrono::steady_clock::now();
      if (!oracle.render(views[v], image)) {
        std::fprintf(stderr, "error: frame %u view %zu: the oracle refused the view\n", frame, v);
        return 1;
      }
      const double oracle_ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      const VisibilityComparison cmp = oracle.compare(image, {objects, clusters});
      const OcclusionAccounting share = meter->measure(views[v], oracle, image, {objects, clusters});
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
      record["camera"] = camera_json(records[v]);
      if (animating) {
        record["frame"] = frame;
        record["time"] = time;
      }
      if (o.json) {
        oracle.visible_sets(image, seen, {});
        for (std::size_t i = 0; i < objects.size(); ++i) kept[i] = objects[i] == CullReason::visible ? 1 : 0;
        record["oracle_visible_nodes"] = node_list(culler, nodes, seen);
        record["kept_nodes"] = node_list(culler, nodes, kept);
      }
      per_view.push_back(std::move(record));
      if (!o.json) {
        if (animating) std::printf("frame %3u  t %8.4f  ", frame, time);
        std::printf(
            "view %3zu  oracle_visible %7llu  kept %7llu  false_culls %llu  tightness %.3f  cull %.3f ms  "
            "occlusion_share %s%s%s\n",
            v, static_cast<unsigned long long>(cmp.oracle_visible), static_cast<unsigned long long>(cmp.kept),
            static_cast<unsigned long long>(cmp.false_culls + cmp.cluster_false_culls), cmp.tightness(),
            stats.total_ms, share_text(share.objects).c_str(),
            culler.cluster_count() > 0 ? "  clusters " : "",
            culler.cluster_count() > 0 ? share_text(share.clusters).c_str() : "");
      }
    }
  }
  double median = 0.0;
  if (!cull_ms.empty()) {
    std::sort(cull_ms.begin(), cull_ms.end());
    median = cull_ms[cull_ms.size() / 2];
  }
  const double tight = tightness(t_objects, t_visible, t_kept);
  if (o.json) {
    nlohmann::json total = {{"views", views.size() * frames}, {"objects", culler.object_count()},
                            {"oracle_visible", t_visible},    {"kept", t_kept},
                            {"false_culls", t_false},         {"tightness", tight},
                            {"cull_ms_median", median}};
    add_share_fields(total, "", t_share.objects);
    add_share_fields(total, "cluster_", t_share.clusters);
    if (animating) {
      total["frames"] = frames;
      total["animate"] = {{"start", anim.start}, {"end", anim.end}, {"steps", anim.steps}};
      // How the culler followed the frames: the object API, or rebuilt (deforming meshes).
      total["culler_per_frame"] = player.deforms() ? "rebuild" : "update";
      total["generated_movers"] = player.generated_movers();
    }
    // Where the node indices come from: the glTF file, or the file `cullkit gen SPEC` writes.
    nlohmann::json node_source = nullptr;
    if (nodes.available()) node_source = o.scene.rfind("gen:", 0) == 0 ? "cullkit gen" : "gltf";
    print_json({{"node_indices", node_source}, {"per_view", per_view}, {"total", total}});
  } else {
    std::printf(
        "total: %sviews %zu  objects %zu  oracle_visible %llu  kept %llu  false_culls %llu  tightness %.3f  "
        "cull_ms_median %.3f  occlusion_share %s%s%s\n",
        animating ? ("frames " + std::to_string(frames) + "  ").c_str() : "", views.size() * frames,
        culler.object_count(), static_cast<unsigned long long>(t_visible),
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
  sub->add_option("--views", opts->views, "Number of random views (1..100000)");
  sub->add_option("--seed", opts->seed, "PRNG seed (0..2^64-1)");
  sub->add_option("--size", opts->size, "Image size WxH (oracle and viewport)");
  sub->add_option("--cull", opts->cull, "Stages: frustum,backface,portal,occlusion | all | none");
  sub->add_option("--structure", opts->structure, "flat, graph, octree, quadtree, kdtree, bsp or bvh");
  sub->add_option("--camera", opts->camera,
                  "Validate one camera instead of random views: gltf:N, a scene camera's name, or "
                  "eye=X,Y,Z:target=X,Y,Z[:up=X,Y,Z][:fovy=DEG]");
  sub->add_option("--animate", opts->animate,
                  "Check every view at STEPS times from START to END seconds (START:END:STEPS): the glTF "
                  "animations, or a generated scene's motion (gen:...,moving=F)");
  sub->add_flag("--json", opts->json, "JSON output");
  return [opts, sub] {
    opts->views_given = sub->count("--views") + sub->count("--seed") > 0;
    return run_validate(*opts);
  };
}

}  // namespace cullkit::cli
