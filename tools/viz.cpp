// The culling visualisation: camera view, bird's-eye view, insets, counters and legend.
#include "viz.hpp"

#include "canvas.hpp"

#include <cullkit/raster/renderer.hpp>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace cullkit::cli {
namespace {

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(text);
  while (std::getline(in, cur, sep)) out.push_back(cur);
  return out;
}

void check(RasterStatus s, const char* what) {
  if (s != RasterStatus::ok)
    throw std::runtime_error(std::string("rasterizer: ") + what + ": " + to_string(s));
}

constexpr glm::vec4 kBackground{0.08f, 0.09f, 0.11f, 1.0f};
constexpr glm::vec4 kSky{0.62f, 0.70f, 0.80f, 1.0f};
constexpr glm::vec4 kText{0.95f, 0.95f, 0.95f, 1.0f};

struct Lights {
  std::array<Light, 2> lights;
  Lighting lighting;
  Lights() {
    lights[0].kind = Light::Kind::directional;
    lights[0].direction = glm::normalize(glm::vec3(-0.45f, -1.0f, -0.3f));
    lights[0].color = glm::vec3(0.85f);
    lights[1].kind = Light::Kind::directional;
    lights[1].direction = glm::normalize(glm::vec3(0.6f, -0.3f, 0.7f));
    lights[1].color = glm::vec3(0.3f);
    lighting.ambient_light = glm::vec3(0.35f);
    lighting.lights = lights;
  }
};

// Draws every object's primitives, split by per-cluster results when the object is clustered.
// `style(reason, base_color)` returns the draw options for a piece with that reason, or nullopt
// to skip it.
template <class Style>
void draw_objects(Renderer& r, const VizFrame& f, Style&& style) {
  const Scene& scene = *f.scene;
  const Culler& culler = *f.culler;
  std::array<std::vector<std::uint32_t>, 5> split_indices;
  for (std::uint32_t i = 0; i < culler.object_count(); ++i) {
    const NodeId node = culler.object_node(i);
    const std::int32_t mesh_index = scene.graph.mesh(node);
    if (mesh_index < 0 || static_cast<std::size_t>(mesh_index) >= scene.meshes.size()) continue;
    const Mesh& mesh = scene.meshes[static_cast<std::size_t>(mesh_index)];
    const CullReason object_reason = f.objects[i];
    const bool clustered =
        culler.object_clusters(i).second > 0 && !f.clusters.empty() && object_reason == CullReason::visible;
    for (std::uint32_t p = 0; p < mesh.primitives.size(); ++p) {
      const Primitive& prim = mesh.primitives[p];
      MeshView view{prim.positions, prim.normals, prim.indices};
      if (!clustered) {
        if (auto opt = style(object_reason, prim.base_color)) {
          opt->model = scene.graph.world(node);
          check(r.draw(view, *opt), "draw");
        }
        continue;
      }
      for (auto& v : split_indices) v.clear();
      for (std::uint32_t t = 0; t < prim.triangle_count(); ++t) {
        const std::uint32_t c = culler.cluster_of_triangle(i, p, t);
        const CullReason reason = c < f.clusters.size() ? f.clusters[c] : CullReason::visible;
        auto& dst = split_indices[static_cast<std::size_t>(reason)];
        dst.insert(dst.end(), prim.indices.begin() + 3 * t, prim.indices.begin() + 3 * t + 3);
      }
      for (std::size_t k = 0; k < split_indices.size(); ++k) {
        if (split_indices[k].empty()) continue;
        if (auto opt = style(static_cast<CullReason>(k), prim.base_color)) {
          opt->model = scene.graph.world(node);
          check(r.draw(MeshView{prim.positions, prim.normals, split_indices[k]}, *opt), "draw");
        }
      }
    }
  }
}

void draw_portals(Renderer& r, const Scene& scene, bool depth_test) {
  LineOptions lo;
  lo.color = glm::vec4(1.0f, 0.85f, 0.2f, 1.0f);
  lo.depth_test = depth_test;
  for (const Portal& p : scene.portals) {
    for (std::size_t k = 0; k < p.polygon.size(); ++k) {
      check(r.draw_line(p.polygon[k], p.polygon[(k + 1) % p.polygon.size()], lo), "portal");
    }
  }
}

// Lime: distinct from every cull-reason colour and from the frustum (yellow) and cell lines.
constexpr glm::vec4 kOccluderColor(0.45f, 1.0f, 0.2f, 1.0f);

// Wire boxes around the occluders of the frame (objects whole, clusters by their boxes).
void draw_occluders(Renderer& r, const VizFrame& f, bool depth_test) {
  LineOptions lo;
  lo.color = kOccluderColor;
  lo.depth_test = depth_test;
  for (const std::uint32_t o : f.occluder_objects) {
    if (o >= f.culler->object_count()) continue;
    const Aabb& b = f.culler->object_bounds(o);
    if (!b.empty()) check(r.draw_box(b.min, b.max, glm::mat4(1.0f), lo), "occluder");
  }
  for (const std::uint32_t k : f.occluder_clusters) {
    if (k >= f.culler->cluster_count()) continue;
    const Aabb& b = f.culler->cluster(k).aabb;
    if (!b.empty()) check(r.draw_box(b.min, b.max, glm::mat4(1.0f), lo), "occluder");
  }
}

// Wire boxes of the traversed structure's nodes down to `max_depth`, shallow levels brighter.
// At most 20000 boxes, shallowest first, so million-object structures stay legible and fast.
void draw_structure_cells(Renderer& r, const VizFrame& f, std::uint32_t max_depth) {
  std::vector<StructureNode> nodes;
  f.culler->structure_nodes(max_depth, nodes);
  std::stable_sort(nodes.begin(), nodes.end(),
                   [](const StructureNode& a, const StructureNode& b) { return a.depth < b.depth; });
  if (nodes.size() > 20000) nodes.resize(20000);
  for (const StructureNode& n : nodes) {
    if (n.box.empty()) continue;
    LineOptions lo;
    const float t = std::min(1.0f, static_cast<float>(n.depth) / static_cast<float>(std::max(1u, max_depth)));
    lo.color = glm::vec4(glm::mix(glm::vec3(1.0f, 0.45f, 0.05f), glm::vec3(1.0f, 0.9f, 0.55f), t), 0.85f);
    lo.depth_test = false;
    check(r.draw_box(n.box.min, n.box.max, glm::mat4(1.0f), lo), "cell");
  }
}

// The renderer and panel buffer of one view: the scratch's (grown once, reused frame after
// frame) or fresh ones.
void prepare_view(std::unique_ptr<Renderer>& r, Framebuffer& fb, int w, int h, int samples,
                  int& have_samples) {
  if (r == nullptr || have_samples != samples) {
    r = std::make_unique<Renderer>(RendererOptions{samples, 0});
    have_samples = samples;
  }
  if (fb.width() != w || fb.height() != h || !fb.has_color()) fb = Framebuffer(w, h, true, true);
}

void camera_view(const VizFrame& f, const VizOptions& o, Framebuffer& fb, Renderer& r, RenderStats& stats,
                 double& ms) {
  const auto t0 = std::chrono::steady_clock::now();
  fb.clear_color(kSky);
  fb.clear_depth(far_depth(f.camera.depth_convention()));
  Lights lights;
  Camera cam = f.camera;
  check(r.begin(fb, cam, lights.lighting), "begin");
  draw_objects(r, f, [&](CullReason reason, const glm::vec4& base) -> std::optional<DrawOptions> {
    DrawOptions d;
    d.cull = CullMode::none;
    if (reason == CullReason::visible) {
      d.shading = ShadingModel::phong;
      d.material.diffuse = glm::vec3(base);
      d.material.ambient = glm::vec3(base) * 0.6f;
      d.material.specular = glm::vec3(0.25f);
      d.material.shininess = 24.0f;
      return d;
    }
    if (!o.overlays.ghosts) return std::nullopt;
    // Frustum-culled pieces lie wholly outside this very frustum: as ghosts they would be
    // transformed and clipped to nothing. Skipping them keeps a 10k-object flight's frames fast.
    if (reason == CullReason::frustum) return std::nullopt;
    d.shading = ShadingModel::unlit;
    d.color_override = reason_color(reason);
    d.xray = true;
    d.xray_alpha = 0.22f;
    d.compare = DepthCompare::always;  // x-ray: ghosts show through what hides them
    d.depth_write = false;
    return d;
  });
  if (o.overlays.portals) draw_portals(r, *f.scene, true);
  if (o.overlays.occluders) draw_occluders(r, f, true);
  if (o.overlays.bounds) {
    for (std::uint32_t i = 0; i < f.culler->object_count(); ++i) {
      LineOptions lo;
      lo.color = reason_color(f.objects[i]);
      const Aabb& b = f.culler->object_bounds(i);
      check(r.draw_box(b.min, b.max, glm::mat4(1.0f), lo), "bounds");
    }
  }
  check(r.end(), "end");
  stats = r.stats();
  ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void top_view(const VizFrame& f, const VizOptions& o, Framebuffer& fb, Renderer& r, RenderStats& stats,
              double& ms) {
  const auto t0 = std::chrono::steady_clock::now();
  const int w = fb.width();
  const int h = fb.height();
  fb.clear_color(glm::vec4(0.16f, 0.17f, 0.2f, 1.0f));
  fb.clear_depth(far_depth(DepthConvention::standard));
  Aabb box = f.bounds;
  box.expand(f.camera.eye());
  if (box.empty()) box = Aabb{glm::vec3(-1.0f), glm::vec3(1.0f)};
  const glm::vec3 c = box.center();
  float hx = std::max(box.half_extents().x, 1e-3f) * 1.06f;
  float hz = std::max(box.half_extents().z, 1e-3f) * 1.06f;
  const float aspect = static_cast<float>(w) / static_cast<float>(h);
  if (hx / hz < aspect) {
    hx = hz * aspect;
  } else {
    hz = hx / aspect;
  }
  // Margins scale with the scene so that the eye, the flattened frustum and the near plane stay
  // apart in float at any size (a fixed 1 m collapses onto the eye from about 4e6 m across).
  const float margin = std::max(1.0f, 1e-3f * std::max({hx, hz, box.max.y - box.min.y}));
  const float top = box.max.y + margin;
  const float depth = box.max.y - box.min.y + 2.0f * margin;
  // Looking straight down (-y) with -z up, built from the axes: no look_at target to subtract.
  glm::mat4 view(1.0f);
  view[0] = glm::vec4(1.0f, 0.0f, 0.0f, 0.0f);
  view[1] = glm::vec4(0.0f, 0.0f, 1.0f, 0.0f);
  view[2] = glm::vec4(0.0f, -1.0f, 0.0f, 0.0f);
  view[3] = glm::vec4(-c.x, c.z, -top, 1.0f);
  Camera cam;
  cam.set_view(view);
  cam.set_orthographic(-hx, hx, -hz, hz, 0.01f * margin, depth);
  Lights lights;
  check(r.begin(fb, cam, lights.lighting), "begin");
  draw_objects(r, f, [&](CullReason reason, const glm::vec4& base) -> std::optional<DrawOptions> {
    DrawOptions d;
    d.cull = CullMode::none;
    d.shading = ShadingModel::flat;
    if (reason == CullReason::visible) {
      d.color_override = glm::vec4(glm::mix(glm::vec3(base), glm::vec3(0.9f), 0.5f), 1.0f);
    } else {
      d.color_override = reason_color(reason);
    }
    return d;
  });
  if (o.overlays.cells) draw_structure_cells(r, f, o.overlays.cell_depth);
  if (o.overlays.occluders) draw_occluders(r, f, false);
  if (o.overlays.cells) {
    LineOptions lo;
    lo.color = glm::vec4(0.3f, 0.9f, 0.9f, 0.8f);
    lo.depth_test = false;
    for (const Cell& cell : f.scene->cells) {
      if (!cell.bounds.empty())
        check(r.draw_box(cell.bounds.min, cell.bounds.max, glm::mat4(1.0f), lo), "cell");
    }
  }
  if (o.overlays.portals) draw_portals(r, *f.scene, false);
  if (o.overlays.frustum) {
    // Frustum corners along the corner rays, the far ones limited to the scene's reach (an
    // infinite far plane, or one far beyond the scene, would leave the picture or float).
    const Camera& fc = f.camera;
    const float reach = std::sqrt(distance_squared(box, fc.eye())) + 2.0f * glm::length(box.half_extents());
    const float far_t = std::min(fc.far_distance(), std::max(reach, fc.near_distance()));
    std::array<glm::vec3, 8> corner;
    for (int k = 0; k < 8; ++k) {
      const Ray ray = fc.ray_through_ndc(glm::vec2((k & 1) ? 1.0f : -1.0f, (k & 2) ? 1.0f : -1.0f));
      corner[static_cast<std::size_t>(k)] =
          ray.origin + ray.direction * ((k & 4) ? far_t : fc.near_distance());
    }
    // Seen from above: flatten the frustum onto a plane just under the top camera (its far
    // corners may lie far above or below the scene, outside the orthographic depth range).
    for (glm::vec3& q : corner) q.y = top - 0.5f * margin;
    LineOptions lo;
    lo.color = glm::vec4(1.0f, 1.0f, 0.3f, 1.0f);
    lo.depth_test = false;
    const int edges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                              {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
    for (const auto& e : edges) check(r.draw_line(corner[e[0]], corner[e[1]], lo), "frustum");
  }
  check(r.end(), "end");
  stats = r.stats();
  ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// One level of a max (farthest-depth) pyramid over `src` (+inf = empty counts as farthest).
std::vector<float> max_reduce(std::span<const float> src, int w, int h, int& ow, int& oh) {
  ow = std::max(1, (w + 1) / 2);
  oh = std::max(1, (h + 1) / 2);
  std::vector<float> out(static_cast<std::size_t>(ow) * oh);
  for (int y = 0; y < oh; ++y) {
    for (int x = 0; x < ow; ++x) {
      float m = -INFINITY;
      for (int dy = 0; dy < 2; ++dy) {
        for (int dx = 0; dx < 2; ++dx) {
          const int sx = std::min(w - 1, 2 * x + dx);
          const int sy = std::min(h - 1, 2 * y + dy);
          m = std::max(m, src[static_cast<std::size_t>(sy) * w + sx]);
        }
      }
      out[static_cast<std::size_t>(y) * ow + x] = m;
    }
  }
  return out;
}

std::string fmt(const char* f, auto... args) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, args...);
  return buf;
}

std::vector<std::string> counter_lines(const VizFrame& f) {
  std::vector<std::string> lines;
  if (!f.title.empty()) lines.push_back(f.title);
  const CullStats& s = *f.stats;
  const std::size_t objects = f.culler->object_count();
  lines.push_back(fmt("objects %zu  kept %llu  clusters kept %llu  triangles kept %llu", objects,
                      static_cast<unsigned long long>(s.objects_visible),
                      static_cast<unsigned long long>(s.clusters_visible),
                      static_cast<unsigned long long>(s.triangles_visible)));
  lines.push_back("stage       tested   culled  tris culled      ms");
  const std::pair<const char*, const StageCounters*> stages[] = {
      {"frustum", &s.frustum}, {"portal", &s.portal}, {"backface", &s.backface}, {"occlusion", &s.occlusion}};
  for (const auto& [name, c] : stages) {
    lines.push_back(fmt("%-10s %7llu  %7llu  %11llu  %6.3f", name,
                        static_cast<unsigned long long>(c->objects_tested),
                        static_cast<unsigned long long>(c->objects_culled + c->clusters_culled),
                        static_cast<unsigned long long>(c->triangles_culled), c->ms));
  }
  lines.push_back(fmt("total %.3f ms   occluders drawn %llu", s.total_ms,
                      static_cast<unsigned long long>(s.occluders_drawn)));
  for (const std::string& l : f.extra_lines) lines.push_back(l);
  return lines;
}

void draw_text_box(Framebuffer& fb, int x, int y, const std::vector<std::string>& lines, int scale) {
  int w = 0;
  for (const auto& l : lines) w = std::max(w, text_size(l, scale).x);
  const int line_h = 11 * scale;
  fill_rect(fb, x, y, x + w + 8 * scale, y + static_cast<int>(lines.size()) * line_h + 6 * scale,
            glm::vec4(0.0f, 0.0f, 0.0f, 0.6f));
  for (std::size_t i = 0; i < lines.size(); ++i) {
    draw_text(fb, x + 4 * scale, y + 3 * scale + static_cast<int>(i) * line_h, lines[i], kText, scale);
  }
}

void draw_legend(Framebuffer& fb, int x, int y, int scale, bool occluders) {
  const std::pair<const char*, CullReason> items[] = {{"visible", CullReason::visible},
                                                      {"frustum", CullReason::frustum},
                                                      {"portal", CullReason::portal},
                                                      {"backface", CullReason::backface},
                                                      {"occlusion", CullReason::occlusion}};
  const int line_h = 11 * scale;
  const int rows = occluders ? 6 : 5;
  fill_rect(fb, x, y, x + 80 * scale, y + rows * line_h + 6 * scale, glm::vec4(0.0f, 0.0f, 0.0f, 0.6f));
  for (int i = 0; i < rows; ++i) {
    const int ly = y + 3 * scale + i * line_h;
    if (i == 5) {
      // Occluders are outlined, not filled: show an outline swatch.
      fill_rect(fb, x + 4 * scale, ly, x + 11 * scale, ly + 7 * scale, kOccluderColor);
      fill_rect(fb, x + 5 * scale, ly + scale, x + 10 * scale, ly + 6 * scale,
                glm::vec4(0.0f, 0.0f, 0.0f, 1.0f));
      draw_text(fb, x + 15 * scale, ly, "occluder", kText, scale);
      continue;
    }
    glm::vec4 c = reason_color(items[i].second);
    c.a = 1.0f;
    fill_rect(fb, x + 4 * scale, ly, x + 11 * scale, ly + 7 * scale, c);
    draw_text(fb, x + 15 * scale, ly, items[i].first, kText, scale);
  }
}

}  // namespace

Overlays parse_overlays(const std::string& text) {
  Overlays o{false, false, false, false, true, false};  // ghosts stay on (--no-ghosts turns them off)
  if (text == "none") return o;
  for (const std::string& name : split(text, ',')) {
    if (name == "cells") {
      o.cells = true;
    } else if (name == "frustum") {
      o.frustum = true;
    } else if (name == "portals") {
      o.portals = true;
    } else if (name == "bounds") {
      o.bounds = true;
    } else if (name == "occluders") {
      o.occluders = true;
    } else {
      throw CLI::ValidationError(
          "--overlay", "unknown overlay '" + name + "' (cells, frustum, portals, occluders, bounds, none)");
    }
  }
  return o;
}

glm::vec4 reason_color(CullReason reason) {
  switch (reason) {
    case CullReason::visible:
      return {0.72f, 0.78f, 0.70f, 1.0f};
    case CullReason::frustum:
      return {0.25f, 0.55f, 1.0f, 1.0f};
    case CullReason::portal:
      return {0.85f, 0.35f, 0.95f, 1.0f};
    case CullReason::backface:
      return {1.0f, 0.62f, 0.15f, 1.0f};
    case CullReason::occlusion:
      return {1.0f, 0.22f, 0.22f, 1.0f};
  }
  return {1.0f, 1.0f, 1.0f, 1.0f};
}

glm::ivec2 camera_panel_size(const VizOptions& o) {
  if (o.view != ViewMode::both) return {o.width, o.height};
  const int cw = std::max(1, static_cast<int>(std::lround(o.width * 0.62)));
  if (o.width - cw < 16) return {o.width, o.height};
  return {cw, o.height};
}

Framebuffer render_visualisation(const VizFrame& f, const VizOptions& o, VizReport* report,
                                 VizScratch* scratch) {
  const auto t0 = std::chrono::steady_clock::now();
  VizScratch local_scratch;
  VizScratch& sc = scratch != nullptr ? *scratch : local_scratch;
  VizReport local;
  VizReport& rep = report != nullptr ? *report : local;
  rep = VizReport{};
  Framebuffer out(o.width, o.height, true, false);
  out.clear_color(kBackground);
  const glm::ivec2 cam_size = camera_panel_size(o);
  const bool has_camera = o.view != ViewMode::top;
  const bool has_top = o.view == ViewMode::top || cam_size.x < o.width;
  const int scale = std::clamp(std::min(o.width, o.height) / 360, 1, 3);
  int top_x = 0;
  if (has_camera) {
    prepare_view(sc.camera_renderer, sc.camera_panel, cam_size.x, cam_size.y, o.samples, sc.camera_samples);
    camera_view(f, o, sc.camera_panel, *sc.camera_renderer, rep.camera, rep.camera_ms);
    blit(out, sc.camera_panel, 0, 0);
    rep.has_camera = true;
    top_x = cam_size.x;
  }
  if (has_top) {
    const int tw = o.width - top_x;
    prepare_view(sc.top_renderer, sc.top_panel, tw, o.height, o.samples, sc.top_samples);
    top_view(f, o, sc.top_panel, *sc.top_renderer, rep.top, rep.top_ms);
    blit(out, sc.top_panel, top_x, 0);
    rep.has_top = true;
    if (top_x > 0) fill_rect(out, top_x, 0, top_x + 1, o.height, glm::vec4(0.0f, 0.0f, 0.0f, 1.0f));
    draw_text(out, top_x + 6 * scale, 6 * scale, "bird's-eye view", kText, scale);
  }
  // Insets: occlusion depth and a Hi-Z level, bottom-left of the camera panel.
  const int panel_w = has_camera ? cam_size.x : o.width;
  if (!f.occlusion_depth.empty() && f.occlusion_width > 0 && f.occlusion_height > 0) {
    const int iw = std::max(16, panel_w / 4);
    const int ih = std::max(8, iw * f.occlusion_height / f.occlusion_width);
    const int y = o.height - ih - 4 * scale;
    if (y > 0 && 2 * iw + 12 * scale < panel_w) {
      const int x0 = 4 * scale;
      draw_depth_inset(out, x0, y, iw, ih, f.occlusion_depth, f.occlusion_width, f.occlusion_height);
      frame_rect(out, x0 - 1, y - 1, x0 + iw + 1, y + ih + 1, kText);
      draw_text(out, x0, y - 10 * scale, "occlusion depth", kText, scale);
      int lw = f.occlusion_width;
      int lh = f.occlusion_height;
      std::vector<float> level(f.occlusion_depth.begin(), f.occlusion_depth.end());
      int n = 0;
      while (n < 3 && lw > 8) {
        int nw = 0;
        int nh = 0;
        level = max_reduce(level, lw, lh, nw, nh);
        lw = nw;
        lh = nh;
        ++n;
      }
      const int x1 = x0 + iw + 8 * scale;
      draw_depth_inset(out, x1, y, iw, ih, level, lw, lh);
      frame_rect(out, x1 - 1, y - 1, x1 + iw + 1, y + ih + 1, kText);
      draw_text(out, x1, y - 10 * scale, fmt("Hi-Z level %d (max, %dx%d)", n, lw, lh), kText, scale);
    }
  }
  if (f.stats != nullptr) draw_text_box(out, 4 * scale, 4 * scale, counter_lines(f), scale);
  const int legend_x = (has_top ? o.width : panel_w) - 84 * scale;
  draw_legend(out, std::max(0, legend_x), has_top ? 18 * scale : 4 * scale, scale,
              o.overlays.occluders && !(f.occluder_objects.empty() && f.occluder_clusters.empty()));
  rep.total_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

nlohmann::json stats_json(const CullStats& s) {
  auto stage = [](const StageCounters& c) {
    return nlohmann::json{{"objects_tested", c.objects_tested},
                          {"objects_culled", c.objects_culled},
                          {"clusters_tested", c.clusters_tested},
                          {"clusters_culled", c.clusters_culled},
                          {"triangles_tested", c.triangles_tested},
                          {"triangles_culled", c.triangles_culled},
                          {"ms", c.ms}};
  };
  return nlohmann::json{{"stages",
                         {{"frustum", stage(s.frustum)},
                          {"portal", stage(s.portal)},
                          {"backface", stage(s.backface)},
                          {"occlusion", stage(s.occlusion)}}},
                        {"objects_visible", s.objects_visible},
                        {"clusters_visible", s.clusters_visible},
                        {"triangles_visible", s.triangles_visible},
                        {"nodes_visited", s.nodes_visited},
                        {"portal_cells_visited", s.portal_cells_visited},
                        {"portal_fallback", s.portal_fallback},
                        {"occluders_drawn", s.occluders_drawn},
                        {"occluder_triangles", s.occluder_triangles},
                        {"total_ms", s.total_ms}};
}

}  // namespace cullkit::cli
