// Shaded renderer (see renderer.hpp): per-draw transform into a frame-wide vertex array, then in
// end(): parallel per-chunk triangle work (trivial reject, homogeneous clipping with attributes,
// fixed-point setup with the same top-left rule as the depth path) and counting-sort binning into
// 64 x 64 tiles in flat arrays, then parallel per-tile rasterisation into tile-local sample
// buffers (exact 64-bit edge functions per sample, perspective-correct attributes), shading and a
// box-filter resolve of the 4 rotated-grid samples. The SIMD path (shaded_raster.hpp) tests the 4
// samples of a pixel per instruction and lights 8 pixels per instruction; the scalar path
// (RendererOptions::simd = scalar) is the per-sample reference it is tested against.
#include <cullkit/raster/lines.hpp>
#include <cullkit/raster/renderer.hpp>
#include <cullkit/scene/cpu_features.hpp>

#include "raster_front_end.hpp"
#include "shaded_raster.hpp"
#include "thread_arena.hpp"
#include "triangle_setup.hpp"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

namespace cullkit {
namespace {

using detail::ShadedTri;
using detail::ShadeRequest;
using detail::tile_shift;
using detail::tile_size;
using detail::TileView;
constexpr int max_lights = 8;
// Clip-vertex layout: x y z w | world xyz | normal xyz | colour rgb.
constexpr int attr_floats = 13;
using ClipVertex = std::array<float, attr_floats>;
// Triangles per front-end chunk: the unit of parallel setup and binning. Fixed (not derived from
// the thread count) so that the per-tile triangle order, hence the image, never depends on it.
constexpr std::size_t chunk_tris = 4096;
// Requests shaded per SIMD call.
constexpr int shade_lanes = 8;

// Sample offsets in 1/256 pixel: one centred sample, or the 4-sample rotated grid
// (0.375, 0.125), (0.875, 0.375), (0.125, 0.625), (0.625, 0.875).
constexpr std::array<std::array<int, 2>, 4> rgss = {{{96, 32}, {224, 96}, {32, 160}, {160, 224}}};
constexpr std::array<std::array<int, 2>, 1> centre = {{{128, 128}}};

struct DrawRecord {
  DrawOptions options;
  glm::vec3 ka, kd;
  float alpha;
  bool mirrored;
  bool has_normals;
  detail::PhongMaterial phong;
};

// A submitted triangle: indices into the frame's vertex array and its draw.
struct FrameTri {
  std::uint32_t v[3];
  std::uint32_t draw;
};

// Front-end output of one chunk: its screen triangles and their tile bins (counting sort: the ids
// of tile t's opaque triangles are ids[start[t]..start[t+1]), x-ray ones at tiles + t).
struct Chunk {
  std::vector<ShadedTri> tris;
  std::vector<std::uint32_t> ids;
  std::vector<std::uint32_t> start;
  std::vector<std::uint32_t> cursor;
  std::uint64_t culled{0};
};

// Per-worker scratch of the tile phase (allocated on first use, reused every frame).
struct TileScratch {
  std::vector<float> depth;
  std::vector<std::uint8_t> color;
  std::vector<ShadeRequest> queue;  // pending Phong requests, shaded shade_lanes at a time
  std::size_t queued{0};
};

struct LineRecord {
  int x0, y0, x1, y1;
  float z0, z1;
  glm::vec4 color;
  bool depth_test;
  float bias;
};

}  // namespace

struct Renderer::Impl {
  RendererOptions options;
  Framebuffer* fb{nullptr};
  Camera camera;
  Lighting lighting;
  std::array<Light, max_lights> lights{};
  int light_count{0};
  detail::PhongFrame phong_frame{};
  glm::vec3 eye{0.0f}, forward{0.0f, 0.0f, -1.0f};
  glm::mat4 view_projection{1.0f};
  int width{0}, height{0}, tiles_x{0}, tiles_y{0};
  bool in_frame{false};
  bool simd{false};  // AVX2 coverage + shading kernels for 4-sample opaque draws
  detail::ClipPlanes planes;
  std::vector<DrawRecord> draws;
  std::vector<ClipVertex> verts;  // every vertex of the frame, transformed
  std::vector<FrameTri> prims;    // every submitted triangle, in submission order
  std::vector<Chunk> chunks;
  std::size_t chunk_count{0};
  std::vector<LineRecord> lines;
  std::vector<std::vector<std::uint32_t>> line_bins;
  std::optional<tbb::enumerable_thread_specific<TileScratch>> scratch;
  TileScratch serial_scratch;
  RenderStats stats;
  detail::ThreadArena arena;

  [[nodiscard]] bool reversed() const noexcept {
    return camera.depth_convention() == DepthConvention::reversed;
  }

  glm::vec3 shade(const DrawRecord& d, const glm::vec3& p, glm::vec3 n) const noexcept {
    const Material& m = d.options.material;
    const glm::vec3 to_eye = eye - p;
    const float eye_len = glm::length(to_eye);
    const glm::vec3 v = eye_len > 0.0f ? to_eye / eye_len : -forward;
    const float nl = glm::length(n);
    n = nl > 0.0f ? n / nl : v;
    if (glm::dot(n, v) < 0.0f) n = -n;  // two-sided
    glm::vec3 c = lighting.ambient_light * d.ka;
    for (int i = 0; i < light_count; ++i) {
      const Light& l = lights[i];
      glm::vec3 L;
      float att = 1.0f, spot = 1.0f;
      if (l.kind == Light::Kind::directional) {
        L = -glm::normalize(l.direction);
      } else {
        const glm::vec3 to_light = l.position - p;
        const float dist = glm::length(to_light);
        if (dist <= 0.0f) continue;
        L = to_light / dist;
        const float denom =
            l.attenuation_constant + l.attenuation_linear * dist + l.attenuation_quadratic * dist * dist;
        att = denom > 0.0f ? 1.0f / denom : 0.0f;
        if (l.kind == Light::Kind::spot) {
          const float cos_angle = glm::dot(glm::normalize(l.direction), -L);
          spot = cos_angle >= l.spot_cutoff_cos ? std::pow(std::max(cos_angle, 0.0f), l.spot_exponent) : 0.0f;
        }
      }
      const float ndotl = glm::dot(n, L);
      if (ndotl <= 0.0f || spot * att <= 0.0f) continue;
      float spec;
      if (lighting.blinn) {
        spec = std::pow(std::max(glm::dot(n, glm::normalize(L + v)), 0.0f), m.shininess);
      } else {
        const glm::vec3 r = 2.0f * ndotl * n - L;
        spec = std::pow(std::max(glm::dot(r, v), 0.0f), m.shininess);
      }
      c += spot * att * l.color * (d.kd * ndotl + m.specular * spec);
    }
    const DepthCue& cue = lighting.depth_cue;
    if (cue.enabled) {
      const float depth = glm::dot(p - eye, forward);
      const float range = cue.far - cue.near;
      float b = range > 0.0f ? (cue.far - depth) / range : 1.0f;
      b = std::clamp(b, cue.b_min, 1.0f);
      c = b * c + (1.0f - b) * cue.color;
    }
    return c;
  }

  template <class F>
  void run(F&& f) {
    arena.run(options.threads, std::forward<F>(f));
  }

  void bin_line(std::uint32_t id, int x0, int y0, int x1, int y1) {
    for (int ty = y0 >> tile_shift; ty <= (y1 >> tile_shift); ++ty)
      for (int tx = x0 >> tile_shift; tx <= (x1 >> tile_shift); ++tx)
        line_bins[std::size_t(ty) * tiles_x + tx].push_back(id);
  }

  // Screen setup of one (clipped) triangle into `out`; culled ones are counted in `culled`.
  void emit(const ClipVertex& a, const ClipVertex& b, const ClipVertex& c, std::uint32_t draw_id,
            std::vector<ShadedTri>& out, std::uint64_t& culled) const {
    const ClipVertex* v[3] = {&a, &b, &c};
    const DrawRecord& rec = draws[draw_id];
    const int attr0 = rec.options.shading == ShadingModel::phong ? 4 : 10;
    const int attr_count = rec.options.shading == ShadingModel::phong ? 6 : 3;
    std::int64_t X[3], Y[3];
    ShadedTri t;
    for (int i = 0; i < 3; ++i) {
      const ClipVertex& p = *v[i];
      detail::ScreenPoint s;
      if (!detail::to_screen(p.data(), width, height, true, s)) {  // pictures: rows top to bottom
        ++culled;
        return;
      }
      const double inv_w = s.inv_w;
      X[i] = detail::round_to_fixed(s.x);
      Y[i] = detail::round_to_fixed(s.y);
      t.z[i] = float(double(p[2]) * inv_w);
      t.inv_w[i] = float(inv_w);
      for (int k = 0; k < detail::shaded_attrs; ++k)
        t.attr_w[i][k] = k < attr_count ? float(double(p[attr0 + k]) * inv_w) : 0.0f;
    }
    std::int64_t area2 = (X[1] - X[0]) * (Y[2] - Y[0]) - (Y[1] - Y[0]) * (X[2] - X[0]);
    if (area2 == 0) {
      ++culled;
      return;
    }
    bool front = area2 < 0;  // pixel y runs down
    if (rec.mirrored) front = !front;
    const CullMode cull = rec.options.cull;
    if ((cull == CullMode::back && !front) || (cull == CullMode::front && front)) {
      ++culled;
      return;
    }
    if (area2 < 0) {
      std::swap(X[1], X[2]);
      std::swap(Y[1], Y[2]);
      std::swap(t.z[1], t.z[2]);
      std::swap(t.inv_w[1], t.inv_w[2]);
      std::swap(t.attr_w[1], t.attr_w[2]);
      area2 = -area2;
    }
    const std::int64_t min_x = std::min({X[0], X[1], X[2]}), max_x = std::max({X[0], X[1], X[2]});
    const std::int64_t min_y = std::min({Y[0], Y[1], Y[2]}), max_y = std::max({Y[0], Y[1], Y[2]});
    t.x0 = int(std::max<std::int64_t>(0, detail::floor_div(min_x, 256)));
    t.y0 = int(std::max<std::int64_t>(0, detail::floor_div(min_y, 256)));
    t.x1 = int(std::min<std::int64_t>(width - 1, detail::floor_div(max_x, 256)));
    t.y1 = int(std::min<std::int64_t>(height - 1, detail::floor_div(max_y, 256)));
    if (t.x0 > t.x1 || t.y0 > t.y1) {
      ++culled;
      return;
    }
    for (int e = 0; e < 3; ++e) {
      const int f = (e + 1) % 3;
      t.a[e] = Y[e] - Y[f];
      t.b[e] = X[f] - X[e];
      const bool top_left = t.a[e] > 0 || (t.a[e] == 0 && t.b[e] > 0);
      t.bias[e] = top_left ? 0 : 1;
      t.c[e] = -t.a[e] * X[e] - t.b[e] * Y[e] - t.bias[e];
    }
    t.inv_area2 = 1.0 / double(area2);
    t.draw = draw_id;
    out.push_back(t);
  }

  RasterStatus draw(const MeshView& mesh, const DrawOptions& o) {
    if (!in_frame) return RasterStatus::not_in_frame;
    const std::size_t nv = mesh.positions.size();
    if (!mesh.normals.empty() && mesh.normals.size() != nv) return RasterStatus::size_mismatch;
    if (mesh.indices.empty() ? nv % 3 != 0 : mesh.indices.size() % 3 != 0) return RasterStatus::bad_index;
    for (auto i : mesh.indices)
      if (i >= nv) return RasterStatus::bad_index;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r)
        if (!std::isfinite(o.model[c][r])) return RasterStatus::non_finite_input;
    if (!(o.xray_alpha > 0.0f && o.xray_alpha <= 1.0f) || !(o.material.shininess > 0.0f))
      return RasterStatus::bad_argument;
    for (const auto& p : mesh.positions)
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        return RasterStatus::non_finite_input;
    for (const auto& n : mesh.normals)
      if (!std::isfinite(n.x) || !std::isfinite(n.y) || !std::isfinite(n.z))
        return RasterStatus::non_finite_input;
    if (verts.size() + nv > std::size_t(UINT32_MAX)) return RasterStatus::bad_argument;

    DrawRecord rec{o, o.material.ambient, o.material.diffuse, 1.0f, false, !mesh.normals.empty(), {}};
    if (o.color_override) {
      rec.kd = glm::vec3(*o.color_override);
      rec.ka = rec.kd;
    }
    if (o.xray) rec.alpha = o.xray_alpha * (o.color_override ? o.color_override->a : 1.0f);
    rec.mirrored = glm::determinant(glm::mat3(o.model)) < 0.0f;
    for (int k = 0; k < 3; ++k) {
      rec.phong.ka[k] = rec.ka[k];
      rec.phong.kd[k] = rec.kd[k];
      rec.phong.ks[k] = o.material.specular[k];
    }
    rec.phong.shininess = o.material.shininess;
    const auto draw_id = std::uint32_t(draws.size());
    draws.push_back(rec);

    const glm::mat3 normal_matrix = glm::transpose(glm::inverse(glm::mat3(o.model)));
    const std::size_t base = verts.size();
    verts.resize(base + nv);
    for (std::size_t i = 0; i < nv; ++i) {
      const glm::vec4 world = o.model * glm::vec4(mesh.positions[i], 1.0f);
      const glm::vec4 clip = view_projection * world;
      const glm::vec3 n = mesh.normals.empty() ? glm::vec3(0.0f) : normal_matrix * mesh.normals[i];
      verts[base + i] = {clip.x, clip.y, clip.z, clip.w, world.x, world.y, world.z, n.x, n.y, n.z, 0, 0, 0};
    }
    const std::size_t tri_count = mesh.indices.empty() ? nv / 3 : mesh.indices.size() / 3;
    const std::size_t first = prims.size();
    prims.resize(first + tri_count);
    for (std::size_t t = 0; t < tri_count; ++t) {
      FrameTri& f = prims[first + t];
      for (int k = 0; k < 3; ++k)
        f.v[k] = std::uint32_t(base + (mesh.indices.empty() ? 3 * t + k : mesh.indices[3 * t + k]));
      f.draw = draw_id;
    }
    stats.triangles += tri_count;
    return RasterStatus::ok;
  }

  // Front end of triangles [begin, end) into chunk `c`: reject, light (flat / Gouraud), clip,
  // set up, then bin by counting sort.
  void process_chunk(Chunk& c, std::size_t begin, std::size_t end) const {
    c.tris.clear();
    c.culled = 0;
    std::array<ClipVertex, detail::max_clip_vertices> poly, tmp;
    for (std::size_t t = begin; t < end; ++t) {
      const FrameTri& f = prims[t];
      const DrawRecord& rec = draws[f.draw];
      const DrawOptions& o = rec.options;
      for (int k = 0; k < 3; ++k) poly[k] = verts[f.v[k]];
      // Trivial reject against the view volume; clip codes against near/far and the guard band.
      const float* const corners[3] = {poly[0].data(), poly[1].data(), poly[2].data()};
      const detail::TriangleClipTest test = detail::test_triangle(planes, corners);
      if (test.reject) {
        ++c.culled;
        continue;
      }
      const std::uint32_t any = test.clip;
      // Face normal in world space (outward for counter-clockwise model-space winding).
      const glm::vec3 pa(poly[0][4], poly[0][5], poly[0][6]), pb(poly[1][4], poly[1][5], poly[1][6]),
          pc(poly[2][4], poly[2][5], poly[2][6]);
      glm::vec3 face = glm::cross(pb - pa, pc - pa);
      if (rec.mirrored) face = -face;
      if (!rec.has_normals) {
        for (int k = 0; k < 3; ++k) poly[k][7] = face.x, poly[k][8] = face.y, poly[k][9] = face.z;
      }
      if (o.shading != ShadingModel::phong) {
        glm::vec3 col[3];
        if (o.shading == ShadingModel::unlit) {
          col[0] = col[1] = col[2] = rec.kd;
        } else if (o.shading == ShadingModel::flat) {
          col[0] = col[1] = col[2] = shade(rec, (pa + pb + pc) / 3.0f, face);
        } else {
          for (int k = 0; k < 3; ++k) {
            const glm::vec3 p(poly[k][4], poly[k][5], poly[k][6]), n(poly[k][7], poly[k][8], poly[k][9]);
            col[k] = shade(rec, p, n);
          }
        }
        for (int k = 0; k < 3; ++k) poly[k][10] = col[k].r, poly[k][11] = col[k].g, poly[k][12] = col[k].b;
      }
      int n = 3;
      if (any != 0) n = detail::clip_polygon<attr_floats>(poly, 3, tmp, planes, any);
      for (int i = 1; i + 1 < n; ++i) emit(poly[0], poly[i], poly[i + 1], f.draw, c.tris, c.culled);
    }
    // Counting sort into tiles: opaque bins first (0..tiles), x-ray bins after.
    const std::size_t tiles = std::size_t(tiles_x) * std::size_t(tiles_y);
    c.start.assign(2 * tiles + 1, 0);
    for (const ShadedTri& t : c.tris) {
      const std::size_t off = draws[t.draw].options.xray ? tiles : 0;
      for (int ty = t.y0 >> tile_shift; ty <= (t.y1 >> tile_shift); ++ty)
        for (int tx = t.x0 >> tile_shift; tx <= (t.x1 >> tile_shift); ++tx)
          ++c.start[off + std::size_t(ty) * std::size_t(tiles_x) + std::size_t(tx) + 1];
    }
    for (std::size_t i = 1; i <= 2 * tiles; ++i) c.start[i] += c.start[i - 1];
    c.ids.resize(c.start[2 * tiles]);
    c.cursor.assign(c.start.begin(), c.start.end() - 1);
    for (std::size_t id = 0; id < c.tris.size(); ++id) {
      const ShadedTri& t = c.tris[id];
      const std::size_t off = draws[t.draw].options.xray ? tiles : 0;
      for (int ty = t.y0 >> tile_shift; ty <= (t.y1 >> tile_shift); ++ty)
        for (int tx = t.x0 >> tile_shift; tx <= (t.x1 >> tile_shift); ++tx)
          c.ids[c.cursor[off + std::size_t(ty) * std::size_t(tiles_x) + std::size_t(tx)]++] =
              std::uint32_t(id);
    }
  }

  RasterStatus draw_line(const glm::vec3& a, const glm::vec3& b, const LineOptions& o) {
    if (!in_frame) return RasterStatus::not_in_frame;
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(a[k]) || !std::isfinite(b[k])) return RasterStatus::non_finite_input;
    const glm::vec4 p0 = view_projection * glm::vec4(a, 1.0f), p1 = view_projection * glm::vec4(b, 1.0f);
    float t0 = 0.0f, t1 = 1.0f;
    if (!clip_line_homogeneous(p0, p1, ndc_z_min(camera.depth_convention()), t0, t1)) return RasterStatus::ok;
    const glm::vec4 c0 = p0 + t0 * (p1 - p0), c1 = p0 + t1 * (p1 - p0);
    const Viewport vp{width, height, true};
    const glm::vec3 s0 = vp.to_screen(glm::vec3(c0) / c0.w), s1 = vp.to_screen(glm::vec3(c1) / c1.w);
    LineRecord l;
    // Clipped endpoints may sit exactly on the far image border: keep them inside.
    l.x0 = std::clamp(int(std::floor(s0.x)), 0, width - 1),
    l.y0 = std::clamp(int(std::floor(s0.y)), 0, height - 1);
    l.x1 = std::clamp(int(std::floor(s1.x)), 0, width - 1),
    l.y1 = std::clamp(int(std::floor(s1.y)), 0, height - 1);
    l.z0 = s0.z, l.z1 = s1.z;
    l.color = o.color;
    l.depth_test = o.depth_test;
    l.bias = o.depth_bias;
    const auto id = std::uint32_t(lines.size());
    lines.push_back(l);
    ++stats.lines;
    bin_line(id, std::min(l.x0, l.x1), std::min(l.y0, l.y1), std::max(l.x0, l.x1), std::max(l.y0, l.y1));
    return RasterStatus::ok;
  }

  // Sample index of the first sample of image pixel (px, py) in the tile buffers.
  template <std::size_t S>
  static std::size_t local(const TileView& tile, int px, int py) noexcept {
    return (std::size_t(py - tile.y0) * std::size_t(tile_size) + std::size_t(px - tile.x0)) * S;
  }

  // Scalar reference: coverage, depth and shading per sample.
  template <std::size_t S>
  void raster_triangle(const ShadedTri& t, const TileView& tile,
                       const std::array<std::array<int, 2>, S>& offs) {
    const DrawRecord& d = draws[t.draw];
    const DrawOptions& o = d.options;
    const int xs = std::max(tile.x0, t.x0), xe = std::min(tile.x1 - 1, t.x1);
    const int ys = std::max(tile.y0, t.y0), ye = std::min(tile.y1 - 1, t.y1);
    // Multisampling for opaque draws: coverage and depth per sample, one shading per pixel at
    // its first covered sample that passes the depth test (so attributes are evaluated inside
    // the triangle), written to every passing sample. X-ray and additive draws blend per sample.
    const bool blend = o.additive || o.xray;
    const float zlo = std::min({t.z[0], t.z[1], t.z[2]}), zhi = std::max({t.z[0], t.z[1], t.z[2]});
    for (int py = ys; py <= ye; ++py) {
      for (int px = xs; px <= xe; ++px) {
        const std::size_t base = local<S>(tile, px, py);
        float sample_z[S];
        double shade_l0 = 0.0, shade_l1 = 0.0;
        unsigned passing = 0;
        for (std::size_t s = 0; s < S; ++s) {
          const std::int64_t X = std::int64_t(px) * 256 + offs[s][0], Y = std::int64_t(py) * 256 + offs[s][1];
          std::int64_t e[3];
          bool inside = true;
          for (int k = 0; k < 3; ++k) {
            e[k] = t.a[k] * X + t.b[k] * Y + t.c[k];
            inside = inside && e[k] >= 0;
          }
          if (!inside) continue;
          // Barycentric weight of vertex (k + 2) % 3 is the (unbiased) edge value of edge k.
          const double l0 = double(e[1] + t.bias[1]) * t.inv_area2;
          const double l1 = double(e[2] + t.bias[2]) * t.inv_area2;
          const double l2 = 1.0 - l0 - l1;
          const float z = std::clamp(float(l0 * t.z[0] + l1 * t.z[1] + l2 * t.z[2]), zlo, zhi);
          if (!o.additive && !depth_passes(o.compare, z, tile.depth[base + s])) continue;
          if (blend) {
            blend_sample(d, t, l0, l1, &tile.color[4 * (base + s)]);
            continue;
          }
          if (passing == 0) shade_l0 = l0, shade_l1 = l1;
          passing |= 1u << s;
          sample_z[s] = z;
        }
        if (passing == 0) continue;
        const glm::u8vec4 c = to_rgba8(glm::vec4(shade_at(d, t, shade_l0, shade_l1), 1.0f));
        for (std::size_t s = 0; s < S; ++s) {
          if ((passing & (1u << s)) == 0) continue;
          std::uint8_t* dst = &tile.color[4 * (base + s)];
          dst[0] = c.r, dst[1] = c.g, dst[2] = c.b, dst[3] = 255;
          if (o.depth_write) tile.depth[base + s] = sample_z[s];
        }
      }
    }
  }

  // Shades the first `n` queued Phong requests with the SIMD shader.
  void shade_batch(TileScratch& ts, const ShadeRequest* req, int n) const {
    const detail::PhongMaterial* mats[shade_lanes];
    for (int i = 0; i < n; ++i) mats[i] = &draws[req[i].tri->draw].phong;
    detail::shade8_avx2(phong_frame, req, mats, n, ts.color.data());
  }

  void flush(TileScratch& ts) const {
    for (std::size_t i = 0; i < ts.queued; i += shade_lanes)
      shade_batch(ts, ts.queue.data() + i, int(std::min<std::size_t>(shade_lanes, ts.queued - i)));
    ts.queued = 0;
  }

  // SIMD path of one opaque 4-sample triangle: coverage and depth now; Phong colours through the
  // queue (full batches now, the rest at the next flush), other shading models right away.
  void raster_triangle_simd(const ShadedTri& t, const TileView& tile, TileScratch& ts) const {
    const DrawRecord& d = draws[t.draw];
    const DrawOptions& o = d.options;
    if (o.shading == ShadingModel::phong) {
      ShadeRequest* q = ts.queue.data();
      ts.queued += std::size_t(detail::cover4_avx2(t, tile, o.compare, o.depth_write, rgss, q + ts.queued));
      const std::size_t full = ts.queued / shade_lanes * shade_lanes;
      for (std::size_t i = 0; i < full; i += shade_lanes) shade_batch(ts, q + i, shade_lanes);
      for (std::size_t i = full; i < ts.queued; ++i) q[i - full] = q[i];
      ts.queued -= full;
      return;
    }
    flush(ts);
    ShadeRequest* q = ts.queue.data();
    const int n = detail::cover4_avx2(t, tile, o.compare, o.depth_write, rgss, q);
    for (int i = 0; i < n; ++i) {
      const glm::u8vec4 c = to_rgba8(glm::vec4(shade_at(d, t, q[i].l0, q[i].l1), 1.0f));
      for (std::uint32_t m = q[i].mask; m != 0; m &= m - 1) {
        std::uint8_t* dst = &tile.color[4 * (std::size_t(q[i].sample) + std::size_t(__builtin_ctz(m)))];
        dst[0] = c.r, dst[1] = c.g, dst[2] = c.b, dst[3] = 255;
      }
    }
  }

  // Colour of a triangle at barycentrics (l0, l1): perspective-correct attributes (interpolate
  // a / w and 1 / w, then divide), then Phong shading or the interpolated vertex colour.
  glm::vec3 shade_at(const DrawRecord& d, const ShadedTri& t, double l0, double l1) const {
    const double l2 = 1.0 - l0 - l1;
    const double iw = l0 * t.inv_w[0] + l1 * t.inv_w[1] + l2 * t.inv_w[2];
    auto attr = [&](int k) {
      return float((l0 * t.attr_w[0][k] + l1 * t.attr_w[1][k] + l2 * t.attr_w[2][k]) / iw);
    };
    if (d.options.shading == ShadingModel::phong)
      return shade(d, {attr(0), attr(1), attr(2)}, {attr(3), attr(4), attr(5)});
    return {attr(0), attr(1), attr(2)};
  }

  // Additive or translucent (x-ray) blend of one sample.
  void blend_sample(const DrawRecord& d, const ShadedTri& t, double l0, double l1, std::uint8_t* dst) const {
    const glm::vec3 rgb = shade_at(d, t, l0, l1);
    if (d.options.additive) {
      const glm::u8vec4 c = to_rgba8(glm::vec4(rgb, 1.0f));
      for (int k = 0; k < 3; ++k) dst[k] = std::uint8_t(std::min(255, int(dst[k]) + int(c[k])));
      return;
    }
    const float a = d.alpha;
    const glm::vec3 old(dst[0] / 255.0f, dst[1] / 255.0f, dst[2] / 255.0f);
    const glm::u8vec4 c = to_rgba8(glm::vec4(a * rgb + (1.0f - a) * old, 1.0f));
    dst[0] = c.r, dst[1] = c.g, dst[2] = c.b, dst[3] = std::max<std::uint8_t>(dst[3], std::uint8_t(255 * a));
  }

  template <std::size_t S>
  void raster_line(const LineRecord& l, const TileView& tile) {
    const bool rev = reversed();
    // bresenham_line walks from the endpoint with the smaller major coordinate: find which one.
    const bool steep = std::abs(l.y1 - l.y0) > std::abs(l.x1 - l.x0);
    const bool from_first = steep ? (l.y0 < l.y1 || (l.y0 == l.y1 && l.x0 <= l.x1))
                                  : (l.x0 < l.x1 || (l.x0 == l.x1 && l.y0 <= l.y1));
    bresenham_line(l.x0, l.y0, l.x1, l.y1, [&](int x, int y, int i, int n) {
      if (x < tile.x0 || x >= tile.x1 || y < tile.y0 || y >= tile.y1) return;
      const float t = n > 1 ? float(i) / float(n - 1) : 0.0f;
      const float z = from_first ? l.z0 + t * (l.z1 - l.z0) : l.z1 + t * (l.z0 - l.z1);
      const std::size_t base = local<S>(tile, x, y);
      for (std::size_t s = 0; s < S; ++s) {
        const float stored = tile.depth[base + s];
        if (l.depth_test && (rev ? z + l.bias < stored : z - l.bias > stored)) continue;
        std::uint8_t* dst = &tile.color[4 * (base + s)];
        const float a = l.color.a;
        for (int k = 0; k < 3; ++k)
          dst[k] = to_rgba8(glm::vec4(a * l.color[k] + (1.0f - a) * dst[k] / 255.0f))[0];
        dst[3] = 255;
      }
    });
  }

  // One tile: load the samples from the framebuffer, opaque triangles (chunk by chunk, each in
  // submission order), x-ray triangles, lines, then resolve back into the framebuffer.
  template <std::size_t S>
  void render_tile(std::size_t tile_index, TileScratch& ts, const std::array<std::array<int, 2>, S>& offs) {
    const int tx = int(tile_index % std::size_t(tiles_x)), ty = int(tile_index / std::size_t(tiles_x));
    constexpr std::size_t tile_samples = std::size_t(tile_size) * std::size_t(tile_size) * S;
    if (ts.depth.size() < tile_samples) {
      ts.depth.resize(tile_samples);
      ts.color.resize(4 * tile_samples);
      ts.queue.resize(std::size_t(tile_size) * std::size_t(tile_size) + shade_lanes);
    }
    ts.queued = 0;
    const TileView tile{ts.depth.data(),
                        ts.color.data(),
                        tx * tile_size,
                        ty * tile_size,
                        std::min(width, (tx + 1) * tile_size),
                        std::min(height, (ty + 1) * tile_size)};
    const std::size_t tiles = std::size_t(tiles_x) * std::size_t(tiles_y);
    // A tile nothing touches keeps its framebuffer contents (the resolve of identical samples is
    // the identity): skip its load and resolve.
    bool work = !line_bins[tile_index].empty();
    for (std::size_t ci = 0; ci < chunk_count && !work; ++ci) {
      const Chunk& c = chunks[ci];
      work = c.start[tile_index] != c.start[tile_index + 1] ||
             c.start[tiles + tile_index] != c.start[tiles + tile_index + 1];
    }
    if (!work) return;
    load_tile<S>(tile, ts);
    for (std::size_t pass = 0; pass < 2; ++pass) {
      const std::size_t bin = pass * tiles + tile_index;
      for (std::size_t ci = 0; ci < chunk_count; ++ci) {
        const Chunk& c = chunks[ci];
        for (std::uint32_t k = c.start[bin]; k < c.start[bin + 1]; ++k) {
          const ShadedTri& t = c.tris[c.ids[k]];
          if constexpr (S == 4) {
            const DrawOptions& o = draws[t.draw].options;
            if (simd && !o.xray && !o.additive) {
              raster_triangle_simd(t, tile, ts);
              continue;
            }
          }
          flush(ts);
          raster_triangle<S>(t, tile, offs);
        }
      }
    }
    flush(ts);
    for (auto id : line_bins[tile_index]) raster_line<S>(lines[id], tile);
    resolve_tile<S>(tile, ts);
  }

  // Framebuffer pixels of the tile into every sample.
  template <std::size_t S>
  void load_tile(const TileView& tile, TileScratch& ts) const {
    const float clear = far_depth(camera.depth_convention());
    const auto color = fb->color();
    const auto depth = fb->depth();
    for (int y = tile.y0; y < tile.y1; ++y) {
      const std::size_t row = std::size_t(y) * std::size_t(width);
      for (int x = tile.x0; x < tile.x1; ++x) {
        const std::size_t i = row + std::size_t(x);
        const std::size_t base = local<S>(tile, x, y);
        std::uint32_t rgba;
        std::memcpy(&rgba, &color[4 * i], 4);
        const float z = depth.empty() ? clear : depth[i];
        for (std::size_t s = 0; s < S; ++s) {
          std::memcpy(&ts.color[4 * (base + s)], &rgba, 4);
          ts.depth[base + s] = z;
        }
      }
    }
  }

  // Box filter of the samples (rounded) and the nearest sample depth back into the framebuffer.
  template <std::size_t S>
  void resolve_tile(const TileView& tile, const TileScratch& ts) const {
    const bool rev = reversed();
    auto color = fb->color();
    auto depth = fb->depth();
    for (int y = tile.y0; y < tile.y1; ++y) {
      const std::size_t row = std::size_t(y) * std::size_t(width);
      for (int x = tile.x0; x < tile.x1; ++x) {
        const std::size_t i = row + std::size_t(x);
        const std::size_t base = local<S>(tile, x, y);
        if constexpr (S == 1) {
          std::memcpy(&color[4 * i], &ts.color[4 * base], 4);
        } else {
#if defined(__SSE2__)
          // 4 samples x RGBA in one register: widen to 16 bits, add the four samples per
          // channel, round and narrow (the same (sum + 2) / 4 as the scalar loop).
          const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(&ts.color[4 * base]));
          const __m128i zero = _mm_setzero_si128();
          __m128i sum = _mm_add_epi16(_mm_unpacklo_epi8(v, zero), _mm_unpackhi_epi8(v, zero));
          sum = _mm_add_epi16(sum, _mm_srli_si128(sum, 8));
          sum = _mm_srli_epi16(_mm_add_epi16(sum, _mm_set1_epi16(2)), 2);
          const int packed = _mm_cvtsi128_si32(_mm_packus_epi16(sum, zero));
          std::memcpy(&color[4 * i], &packed, 4);
#else
          for (int k = 0; k < 4; ++k) {
            unsigned sum = 0;
            for (std::size_t s = 0; s < S; ++s) sum += ts.color[4 * (base + s) + std::size_t(k)];
            color[4 * i + std::size_t(k)] = std::uint8_t((sum + unsigned(S) / 2) / unsigned(S));
          }
#endif
        }
        if (!depth.empty()) {
          float z = ts.depth[base];
          for (std::size_t s = 1; s < S; ++s)
            z = rev ? std::max(z, ts.depth[base + s]) : std::min(z, ts.depth[base + s]);
          depth[i] = z;
        }
      }
    }
  }

  RasterStatus end() {
    if (!in_frame) return RasterStatus::not_in_frame;
    in_frame = false;
    const std::size_t S = std::size_t(options.samples);
    const std::size_t tiles = std::size_t(tiles_x) * std::size_t(tiles_y);
    chunk_count = (prims.size() + chunk_tris - 1) / chunk_tris;
    if (chunks.size() < chunk_count) chunks.resize(chunk_count);
    run([&](bool parallel) {
      auto front = [&](std::size_t ci) {
        process_chunk(chunks[ci], ci * chunk_tris, std::min(prims.size(), (ci + 1) * chunk_tris));
      };
      auto body = [&](std::size_t t, TileScratch& ts) {
        if (S == 4) {
          render_tile<4>(t, ts, rgss);
        } else {
          render_tile<1>(t, ts, centre);
        }
      };
      if (parallel) {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunk_count, 1),
                          [&](const tbb::blocked_range<std::size_t>& rr) {
                            for (std::size_t c = rr.begin(); c != rr.end(); ++c) front(c);
                          });
        if (!scratch) scratch.emplace();
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, tiles, 1),
                          [&](const tbb::blocked_range<std::size_t>& rr) {
                            TileScratch& ts = scratch->local();
                            for (std::size_t t = rr.begin(); t != rr.end(); ++t) body(t, ts);
                          });
      } else {
        for (std::size_t c = 0; c < chunk_count; ++c) front(c);
        for (std::size_t t = 0; t < tiles; ++t) body(t, serial_scratch);
      }
    });
    for (std::size_t ci = 0; ci < chunk_count; ++ci) {
      stats.culled += chunks[ci].culled;
      stats.drawn += chunks[ci].tris.size();
    }
    fb = nullptr;
    return RasterStatus::ok;
  }

  RasterStatus begin(Framebuffer& target, const Camera& cam, const Lighting& light) {
    in_frame = false;
    if (!target.has_color()) return RasterStatus::bad_argument;
    const glm::mat4 vp = cam.view_projection();
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r)
        if (!std::isfinite(vp[c][r])) return RasterStatus::non_finite_input;
    fb = &target;
    camera = cam;
    lighting = light;
    light_count = int(std::min<std::size_t>(light.lights.size(), max_lights));
    for (int i = 0; i < light_count; ++i) lights[i] = light.lights[i];
    lighting.lights = {};
    eye = cam.eye();
    forward = cam.forward();
    view_projection = vp;
    width = target.width(), height = target.height();
    tiles_x = detail::tile_count(width);
    tiles_y = detail::tile_count(height);
    planes = detail::make_viewport_clip_planes(ndc_z_min(cam.depth_convention()), width, height);
    set_phong_frame();
    const std::size_t tiles = std::size_t(tiles_x) * std::size_t(tiles_y);
    if (line_bins.size() < tiles) line_bins.resize(tiles);
    for (auto& b : line_bins) b.clear();
    draws.clear();
    verts.clear();
    prims.clear();
    lines.clear();
    stats = {};
    in_frame = true;
    return RasterStatus::ok;
  }

  // The frame's lighting in the SIMD shader's layout.
  void set_phong_frame() {
    detail::PhongFrame& f = phong_frame;
    for (int k = 0; k < 3; ++k) {
      f.eye[k] = eye[k];
      f.forward[k] = forward[k];
      f.ambient[k] = lighting.ambient_light[k];
      f.cue_color[k] = lighting.depth_cue.color[k];
    }
    f.light_count = light_count;
    for (int i = 0; i < light_count; ++i) {
      const Light& l = lights[i];
      f.kind[i] = l.kind == Light::Kind::point ? 0 : (l.kind == Light::Kind::directional ? 1 : 2);
      const glm::vec3 dir = glm::normalize(l.direction);
      for (int k = 0; k < 3; ++k) {
        f.pos[i][k] = l.position[k];
        f.dir[i][k] = dir[k];
        f.color[i][k] = l.color[k];
      }
      f.att[i][0] = l.attenuation_constant;
      f.att[i][1] = l.attenuation_linear;
      f.att[i][2] = l.attenuation_quadratic;
      f.spot_exp[i] = l.spot_exponent;
      f.spot_cos[i] = l.spot_cutoff_cos;
    }
    f.blinn = lighting.blinn;
    f.cue = lighting.depth_cue.enabled;
    f.cue_near = lighting.depth_cue.near;
    f.cue_far = lighting.depth_cue.far;
    f.cue_bmin = lighting.depth_cue.b_min;
  }
};

Renderer::Renderer(const RendererOptions& options) : impl_(std::make_unique<Impl>()) {
  if (options.samples != 1 && options.samples != 4) {
    throw std::invalid_argument("Renderer: samples must be 1 or 4, got " + std::to_string(options.samples));
  }
  if (options.threads < 0) throw std::invalid_argument("Renderer: threads must be >= 0");
  impl_->options = options;
  // AVX2 kernels unless the scalar reference is asked for (or the CPU lacks AVX2).
  impl_->simd = options.simd != SimdLevel::scalar && cpu_has_avx2();
}
Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

RasterStatus Renderer::begin(Framebuffer& fb, const Camera& camera, const Lighting& lighting) {
  return impl_->begin(fb, camera, lighting);
}
RasterStatus Renderer::draw(const MeshView& mesh, const DrawOptions& options) {
  return impl_->draw(mesh, options);
}
RasterStatus Renderer::draw_line(const glm::vec3& a, const glm::vec3& b, const LineOptions& options) {
  return impl_->draw_line(a, b, options);
}
RasterStatus Renderer::draw_box(const glm::vec3& lo, const glm::vec3& hi, const glm::mat4& model,
                                const LineOptions& options) {
  glm::vec3 c[8];
  for (int i = 0; i < 8; ++i) {
    const glm::vec3 p((i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z);
    c[i] = glm::vec3(model * glm::vec4(p, 1.0f));
  }
  static constexpr int edges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                                       {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  for (const auto& e : edges) {
    const RasterStatus s = impl_->draw_line(c[e[0]], c[e[1]], options);
    if (s != RasterStatus::ok) return s;
  }
  return RasterStatus::ok;
}
RasterStatus Renderer::end() {
  return impl_->end();
}
const RenderStats& Renderer::stats() const noexcept {
  return impl_->stats;
}

void draw_line_2d(Framebuffer& fb, int x0, int y0, int x1, int y1, const glm::vec4& color) noexcept {
  if (!fb.has_color()) return;
  const glm::u8vec4 c = to_rgba8(color);
  auto px = fb.color();
  bresenham_line(x0, y0, x1, y1, [&](int x, int y, int, int) {
    if (x < 0 || y < 0 || x >= fb.width() || y >= fb.height()) return;
    const std::size_t i = 4 * (std::size_t(y) * std::size_t(fb.width()) + std::size_t(x));
    px[i] = c.r, px[i + 1] = c.g, px[i + 2] = c.b, px[i + 3] = c.a;
  });
}

}  // namespace cullkit
