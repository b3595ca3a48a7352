// Shaded 1920x1080 4x-multisampled Blinn-Phong frames of every shared scene, cullkit's Renderer
// against glref (../shared/tools/glref: Mesa llvmpipe through EGL) in the same run and with the
// same camera. One benchmark per scene (BM_ShadedVsGlref/<scene>); counters: cullkit_ms and
// glref_ms (medians of the timed frames, each after one warm-up frame) and ratio = glref_ms /
// cullkit_ms (> 1: cullkit is faster).
//
// Camera: glref's default framing (fovy 45 degrees, eye on the +z/+y side at 1.1 bounding radii
// over the sine of the smaller half field of view, near / far = 0.01 / 10 scene diagonals),
// computed here from cullkit's scene bounds and passed to glref explicitly with --camera, so both
// draw exactly the same view. Lighting follows glref's shader: one directional light towards
// (0.4, 1, 0.6), colour = base * (0.15 + 0.85 n.l) + 0.3 spec^32 (glref then applies a gamma,
// which costs nothing measurable). Back faces of single-sided materials are culled (glTF rule).
//
// glref is found through $CULLKIT_GLREF or at /tmp/glref-build/glref (build it out of tree with
// `cmake -S ../shared/tools/glref -B /tmp/glref-build && cmake --build /tmp/glref-build`); without
// it cullkit is still timed and glref_ms / ratio are absent. $CULLKIT_GLREF_OUT=DIR writes both
// pictures of each scene there (cullkit_<scene>.png, glref_<scene>.png).
#include <cullkit/raster/renderer.hpp>
#include <cullkit/scene/open_scene.hpp>

#include <benchmark/benchmark.h>
#include <nlohmann/json.hpp>

#include "bench_draw_scene.hpp"
#include "test_data.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace cullkit {
namespace {

constexpr int kWidth = 1920, kHeight = 1080, kFrames = 5;

struct SceneEntry {
  std::string name;
  std::string path;
};

std::vector<SceneEntry> shared_scenes() {
  std::vector<SceneEntry> out;
  const auto dir = test::shared_data_dir();
  if (!dir) return out;
  std::ifstream mf(*dir / "scenes" / "manifest.json");
  if (!mf) return out;
  for (const auto& e : nlohmann::json::parse(mf)) {
    if (e.value("split", "") != "shared") continue;
    out.push_back({e["name"].get<std::string>(),
                   (*dir / "scenes" / e["name"].get<std::string>() / e["main"].get<std::string>()).string()});
  }
  return out;
}

std::string glref_binary() {
  if (const char* env = std::getenv("CULLKIT_GLREF"); env != nullptr && *env != '\0') return env;
  return "/tmp/glref-build/glref";
}

// glref's default camera for these bounds (see the file comment).
struct GlCamera {
  glm::vec3 eye, target;
  float fovy_degrees, near, far;
};
GlCamera glref_camera(const Aabb& b) {
  const glm::vec3 c = 0.5f * (b.min + b.max);
  const float diag = glm::length(b.max - b.min);
  const float r = 0.5f * diag;
  const float half = glm::radians(45.0f) * 0.5f;
  const float half_min = std::min(half, std::atan(std::tan(half) * float(kWidth) / float(kHeight)));
  return {c + glm::normalize(glm::vec3(0, 0.5f, 1)) * (1.1f * r / std::sin(half_min)), c, 45.0f, 0.01f * diag,
          10.0f * diag};
}

// Runs glref on `scene` with `cam`; returns its JSON, or null when it is absent or failed.
nlohmann::json run_glref(const std::string& scene, const GlCamera& cam, const std::string& png) {
  const std::string bin = glref_binary();
  if (!std::filesystem::exists(bin)) return nullptr;
  char spec[512];
  std::snprintf(
      spec, sizeof spec, "eye=%.9g,%.9g,%.9g:target=%.9g,%.9g,%.9g:up=0,1,0:fovy=%.9g:near=%.9g:far=%.9g",
      double(cam.eye.x), double(cam.eye.y), double(cam.eye.z), double(cam.target.x), double(cam.target.y),
      double(cam.target.z), double(cam.fovy_degrees), double(cam.near), double(cam.far));
  std::string cmd = "'" + bin + "' '" + scene + "' --camera '" + spec + "' --size " + std::to_string(kWidth) +
                    "x" + std::to_string(kHeight) + " --msaa 4 --frames " + std::to_string(kFrames);
  if (!png.empty()) cmd += " --out '" + png + "'";
  cmd += " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return nullptr;
  std::string text;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) text.append(buf, n);
  if (pclose(p) != 0) return nullptr;
  const auto j = nlohmann::json::parse(text, nullptr, false);
  return j.is_discarded() ? nlohmann::json(nullptr) : j;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

void BM_ShadedVsGlref(benchmark::State& state, const SceneEntry& entry) {
  static std::map<std::string, std::unique_ptr<Scene>> cache;
  auto& scene = cache[entry.path];
  if (!scene) scene = std::make_unique<Scene>(open_scene(entry.path));
  const Aabb bounds = compute_stats(*scene).bounds;
  const GlCamera gc = glref_camera(bounds);
  Camera cam = Camera::look_at(gc.eye, gc.target, {0, 1, 0});
  cam.set_perspective(glm::radians(gc.fovy_degrees), float(kWidth) / float(kHeight), gc.near, gc.far);
  Light light;
  light.kind = Light::Kind::directional;
  light.direction = -glm::normalize(glm::vec3(0.4f, 1.0f, 0.6f));
  light.color = glm::vec3(0.85f);
  Lighting lighting;
  lighting.ambient_light = glm::vec3(0.15f);
  lighting.lights = {&light, 1};
  Framebuffer fb(kWidth, kHeight);
  Renderer r({4, 0});
  const auto instances = scene->mesh_instances();
  std::uint64_t triangles = 0;
  auto frame = [&] {
    fb.clear_color({0.55f, 0.6f, 0.68f, 1.0f});
    fb.clear_depth(1.0f);
    (void)r.begin(fb, cam, lighting);
    bench::draw_scene(r, *scene, instances, [](const Primitive& p, Material& m) {
      m.ambient = glm::vec3(p.base_color);
      m.specular = glm::vec3(0.3f / 0.85f);
      m.shininess = 32.0f;
    });
    (void)r.end();
    triangles = r.stats().triangles;
    benchmark::DoNotOptimize(fb.color().data());
  };
  const char* out_dir = std::getenv("CULLKIT_GLREF_OUT");
  const std::string glref_png = out_dir ? std::string(out_dir) + "/glref_" + entry.name + ".png" : "";
  const nlohmann::json gl = run_glref(entry.path, gc, glref_png);
  frame();  // warm-up: scratch buffers reach their size
  std::vector<double> ms;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    frame();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  if (out_dir) (void)write_color_png(fb, std::string(out_dir) + "/cullkit_" + entry.name + ".png");
  const double ck = median(ms);
  state.counters["cullkit_ms"] = ck;
  std::string label = entry.name + " " + std::to_string(triangles) + " triangles";
  if (gl.is_object() && gl.contains("median_ms")) {
    const double g = gl["median_ms"].get<double>();
    state.counters["glref_ms"] = g;
    state.counters["ratio"] = g / ck;
  } else {
    label += " (glref not run: build ../shared/tools/glref into /tmp/glref-build or set CULLKIT_GLREF)";
  }
  state.SetLabel(label);
}

[[maybe_unused]] const bool registered = [] {
  for (const SceneEntry& e : shared_scenes()) {
    benchmark::RegisterBenchmark(("BM_ShadedVsGlref/" + e.name).c_str(),
                                 [e](benchmark::State& s) { BM_ShadedVsGlref(s, e); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->Iterations(kFrames);
  }
  return true;
}();

}  // namespace
}  // namespace cullkit
