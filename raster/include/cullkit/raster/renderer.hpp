#pragma once
// Shaded rasteriser for visualisation images: triangle meshes with a model matrix, flat / Gouraud /
// Phong shading with the Phong (1975) or Blinn-Phong (Blinn 1977) lighting model, per-object colour
// override, x-ray (translucent) mode, optional 4x rotated-grid multisampling, and 3D lines.
//
// Frame model: begin(framebuffer, camera, lighting), any number of draw()/draw_line() calls (these
// validate and transform the vertices into the frame; the mesh's arrays are not used after the
// call returns), then end() clips, sets up and bins the triangles in parallel chunks, rasterises
// all 64 x 64 tiles in parallel with TBB and resolves into the framebuffer. Per tile: opaque
// triangles in submission order, then x-ray triangles in submission order, then lines. The image
// never depends on the thread count.
//
// Lighting (per light, world space, p = surface point, n = unit normal, v = unit vector to the
// eye, L = unit vector to the light, dist = |light - p|):
//   C = ambient_light * ka + sum_lights spot * att * C_light * (kd * max(n.L, 0) + ks * spec)
//   spec = max(n.h, 0)^s with h = normalize(L + v) (Blinn-Phong) or max(r.v, 0)^s with
//          r = 2 n (n.L) - L (Phong), only where n.L > 0
//   att  = 1 / (c0 + c1 dist + c2 dist^2) (OpenGL's attenuation; c0 = 1 by default)
//   spot = max(dot(spot_dir, -L), 0)^f inside the cut-off cone, 0 outside (point lights: 1)
//   depth cueing: C_final = b C + (1 - b) C_dc with b = clamp((far - d) / (far - near), b_min, 1)
//          over the view depth d (1 at `near` and closer).
// Two-sided lighting: normals are flipped towards the viewer, so back faces are lit when drawn.
#include <cullkit/raster/camera.hpp>
#include <cullkit/raster/framebuffer.hpp>
#include <cullkit/raster/raster_types.hpp>

#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <span>

namespace cullkit {

/// How triangles are shaded.
enum class ShadingModel : std::uint8_t {
  unlit,    ///< Material diffuse colour (or the override) without lighting.
  flat,     ///< Lighting once per triangle (centroid, geometric normal).
  gouraud,  ///< Lighting per vertex, colours interpolated perspective-correctly.
  phong,    ///< Position and normal interpolated perspective-correctly, lighting per sample.
};

/// Surface material (ambient, diffuse and specular reflectances as RGB vectors, values in [0, 1]).
struct Material {
  glm::vec3 ambient{0.2f};   ///< k_a.
  glm::vec3 diffuse{0.8f};   ///< k_d (also the unlit colour).
  glm::vec3 specular{0.3f};  ///< k_s.
  float shininess{32.0f};    ///< Exponent s (> 0).
};

/// A light source.
struct Light {
  /// Light kind.
  enum class Kind : std::uint8_t { point, directional, spot };
  Kind kind{Kind::point};                  ///< Kind.
  glm::vec3 position{0.0f};                ///< World position (point, spot).
  glm::vec3 direction{0.0f, -1.0f, 0.0f};  ///< Direction the light travels (directional, spot).
  glm::vec3 color{1.0f};                   ///< Intensity C_l per channel.
  float attenuation_constant{1.0f};        ///< c0.
  float attenuation_linear{0.0f};          ///< c1 (per world unit).
  float attenuation_quadratic{0.0f};       ///< c2 (per world unit squared).
  float spot_exponent{8.0f};               ///< f of the spot factor.
  float spot_cutoff_cos{0.8f};             ///< cos of the cone half-angle; outside the cone spot = 0.
};

/// Depth cueing (OpenGL linear fog): blends towards `color` with view depth between near and far.
struct DepthCue {
  bool enabled{false};                 ///< Off by default.
  glm::vec3 color{0.55f, 0.6f, 0.7f};  ///< C_dc (blue-grey).
  float near{1.0f};                    ///< View depth where b = 1.
  float far{100.0f};                   ///< View depth where b = b_min.
  float b_min{0.0f};                   ///< Lowest weight of the object colour.
};

/// Lights and global lighting parameters of a frame (the lights are copied by begin()).
struct Lighting {
  glm::vec3 ambient_light{0.3f};  ///< C_A.
  std::span<const Light> lights;  ///< Light sources (at most 8 are used).
  bool blinn{true};               ///< Blinn-Phong half vector (true) or Phong reflection.
  DepthCue depth_cue;             ///< Depth cueing.
};

/// A triangle mesh to draw (model-space positions; optional per-vertex normals).
struct MeshView {
  std::span<const glm::vec3> positions;    ///< Vertex positions.
  std::span<const glm::vec3> normals;      ///< Empty or one per position (else face normals).
  std::span<const std::uint32_t> indices;  ///< 3 per triangle; empty = positions taken in threes.
};

/// Per-draw state.
struct DrawOptions {
  glm::mat4 model{1.0f};                      ///< Model-to-world matrix.
  CullMode cull{CullMode::back};              ///< Face culling (mirror matrices handled).
  ShadingModel shading{ShadingModel::phong};  ///< Shading.
  Material material;                          ///< Material.
  std::optional<glm::vec4> color_override;    ///< Replaces k_d (and k_a) by this colour.
  bool xray{false};                           ///< Translucent: blends, tests but never writes depth.
  float xray_alpha{0.25f};                    ///< Opacity in x-ray mode, (0, 1].
  DepthCompare compare{DepthCompare::less};   ///< Depth test (use greater for reversed-Z).
  bool depth_write{true};                     ///< Writes depth when the test passes (not in x-ray).
  bool additive{false};  ///< Debug: adds the colour (saturating) instead of replacing it, no depth
                         ///< test or write; with colour 1/255 the red channel counts coverage.
};

/// Options of a 3D line.
struct LineOptions {
  glm::vec4 color{1.0f};    ///< RGBA, alpha blends.
  bool depth_test{true};    ///< Hidden behind nearer surfaces when true (never writes depth).
  float depth_bias{1e-5f};  ///< NDC slack so lines on surfaces stay visible.
};

/// Construction options of a Renderer.
struct RendererOptions {
  int samples{1};  ///< 1 or 4 (4 = rotated-grid multisampling: per-sample depth, one shade per pixel).
  int threads{0};  ///< 0 = TBB's default, 1 = calling thread, n = at most n.
  /// Kernels: scalar = the per-sample reference; any other level uses the AVX2 kernels for
  /// opaque 4-sample draws when the CPU has AVX2 (same coverage and depth bits, colours within
  /// 2/255 of the reference), the reference elsewhere.
  SimdLevel simd{SimdLevel::best};
};

/// Counters of the last frame.
struct RenderStats {
  std::uint64_t triangles{0};  ///< Submitted.
  std::uint64_t culled{0};     ///< Outside, backfacing or degenerate.
  std::uint64_t drawn{0};      ///< Screen triangles binned (after clipping).
  std::uint64_t lines{0};      ///< Line segments drawn (after clipping).
};

/// The shaded renderer. Reuses its scratch between frames. One frame at a time; not thread-safe
/// itself (it parallelises internally in end()).
class Renderer {
 public:
  /// Creates a renderer; throws std::invalid_argument when samples is not 1 or 4.
  explicit Renderer(const RendererOptions& options = {});
  ~Renderer();
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;

  /// Starts a frame into `fb` (its contents are kept: clear it first). The framebuffer must stay
  /// alive until end(). bad_argument without a colour plane.
  [[nodiscard]] RasterStatus begin(Framebuffer& fb, const Camera& camera, const Lighting& lighting);
  /// Draws a mesh. bad_index / non_finite_input / bad_argument name the problem; nothing of a
  /// failing call is drawn.
  [[nodiscard]] RasterStatus draw(const MeshView& mesh, const DrawOptions& options);
  /// Draws a world-space segment (clipped in homogeneous space, Bresenham in screen space).
  [[nodiscard]] RasterStatus draw_line(const glm::vec3& a, const glm::vec3& b, const LineOptions& options);
  /// Draws the 12 edges of the box with corners lo, hi transformed by `model`.
  [[nodiscard]] RasterStatus draw_box(const glm::vec3& lo, const glm::vec3& hi, const glm::mat4& model,
                                      const LineOptions& options);
  /// Rasterises and resolves the frame into the framebuffer given to begin().
  [[nodiscard]] RasterStatus end();

  /// Counters of the last frame.
  [[nodiscard]] const RenderStats& stats() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Draws a screen-space Bresenham line into `fb` (pixels outside are skipped), no depth test.
void draw_line_2d(Framebuffer& fb, int x0, int y0, int x1, int y1, const glm::vec4& color) noexcept;

}  // namespace cullkit
