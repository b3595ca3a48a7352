#pragma once
// Conservative occlusion buffer: occluder triangles drawn depth-only into a tiled farthest-depth
// buffer, then boxes or screen rectangles tested against it. Usable on its own (as engines use
// Intel's Masked Occlusion Culling) and by the Culler's occlusion stage.
//
// Contract (perspective projections; clip w = view depth):
// * Each pixel holds an upper bound D of the view depth at which occluder geometry covers the
//   WHOLE pixel square: every point that projects into the pixel at a view depth > D is hidden
//   by a drawn triangle. Empty pixels hold +infinity. Pixel (i, j) is the square
//   [i, i+1) x [j, j+1) of x_s = (x_ndc + 1) W / 2, y_s = (1 - y_ndc) H / 2 (row 0 on top).
// * Coverage is inner-conservative per pixel square, made watertight across shared edges: a
//   pixel straddling edge e of triangle A counts as covered when the part beyond e lies inside
//   the neighbour B across e (B's other two edges contain the square and B lies on the other
//   side of e on screen), because then the square lies in A u B. Its depth bound is then the
//   farther of A's and B's planes over the square. Silhouette edges stay inner-conservative.
// * Depth: 1/w is affine in screen space, so the farthest depth of a triangle's plane over a
//   square is at one corner; it is evaluated in float with an error bound derived per triangle
//   (coefficient magnitudes times the screen extent) subtracted from 1/w, so rounding can only
//   make the stored depth farther.
// * Homogeneous rasterisation (Olano and Greer 1997): edge and depth functions come from cross
//   products of the clip-space vertices in double (products of floats are exact there), so no
//   clipped vertex is ever computed; a triangle reaching in front of the near plane is drawn
//   where it lies beyond it (one more edge: 1/w <= 1/near), never skipped, and any finite input
//   is drawn exactly up to the margins above (a triangle with |x|, |y| = 3e38 covering the
//   viewport fills it).
// * Tests: a rectangle is hidden when every pixel in it holds a depth < nearest_w / (1 + 1e-5);
//   tiles of 8 x 8 pixels keep their farthest depth (a two-level hierarchy in the spirit of
//   Greene, Kass and Miller's hierarchical Z-buffer, 1993) so a hidden tile costs one compare.
//   A box reaching in front of the near plane is never hidden.
// * Union coverage (dense meshes, whose triangles are smaller than a pixel): for one draw lying
//   wholly beyond the near plane, let F be its triangles of the dominant screen orientation and
//   U their union on screen. An edge of an F triangle is interior when the table's neighbour
//   across it is consistently oriented and lies strictly on the other side on screen (it is then
//   in F too); every point of an interior edge's relative interior is inside U, and so is every
//   vertex whose edges are all interior (its triangles close a fan around it), so the boundary of
//   U lies on the other edges: the contour. A pixel square that no contour edge touches (with a
//   margin) is wholly inside or wholly outside U, and it is inside exactly when the F triangles
//   covering its centre number more than zero, counted as a winding number by a scanline of edge
//   crossings. Such a pixel gets, as its inverse-depth bound, the smallest 1/(farthest vertex
//   depth) over the F triangles whose pixel box touches its tile: each point of the square lies
//   in one of them, no farther than that triangle's farthest vertex (depth is affine over a
//   triangle). It relies on `opposite` being the table of the drawn indices (neighbours drawn).
// Kernels: scalar reference, SSE4.1, AVX2 and AVX-512 (chosen at run time), identical bits.
#include <cullkit/raster/camera.hpp>
#include <cullkit/raster/framebuffer.hpp>
#include <cullkit/raster/raster_types.hpp>
#include <cullkit/scene/aabb.hpp>
#include <cullkit/scene/parallelepiped.hpp>

#include <glm/glm.hpp>

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace cullkit {

/// What the buffer measures as depth. Perspective: clip w (view depth). Orthographic: clip w is 1
/// everywhere, so the normalised depth t ((z_ndc + 1) / 2 standard, 1 - z_ndc reversed; 0 at the
/// near plane, 1 at the far plane), affine in screen space, is re-encoded as w' = 1 / (4 - t):
/// strictly increasing in t and with 1/w' affine in screen space, so the same conservative
/// machinery applies unchanged. The near plane is then w' = 1/4.
enum class OcclusionProjection : std::uint8_t {
  perspective,            ///< Depth = clip w.
  orthographic_standard,  ///< Depth = 1 / (4 - t), NDC z in [-1, 1].
  orthographic_reversed,  ///< Depth = 1 / (4 - t), reversed-Z NDC z in [0, 1].
};

/// The projection mode of a view-projection matrix (orthographic when its last row is
/// (0, 0, 0, 1)) under depth convention `depth`.
[[nodiscard]] OcclusionProjection occlusion_projection(const glm::mat4& view_projection,
                                                       DepthConvention depth) noexcept;

/// Re-encodes a clip-space vertex for `mode`: itself (perspective), or (x_ndc w', y_ndc w', 0, w')
/// (orthographic), with w' <= 0 when the vertex is beyond t = 3.5 or non-finite.
[[nodiscard]] glm::vec4 encode_occlusion_clip(const glm::vec4& clip, OcclusionProjection mode) noexcept;

/// Marks a triangle edge without a neighbour in an opposite-vertex table.
inline constexpr std::uint32_t no_opposite_vertex = 0xffffffffu;
/// Set in an opposite-vertex entry when the neighbour traverses the shared edge in the same
/// direction (inconsistently oriented mesh); the low 31 bits are still the vertex.
inline constexpr std::uint32_t opposite_inconsistent = 0x80000000u;

/// Fills `opposite` (3 entries per triangle of `indices`) with, for edge i of each triangle
/// (vertices i and (i + 1) % 3), the vertex of the other triangle sharing that edge (with
/// opposite_inconsistent set when both traverse it in the same direction), or
/// no_opposite_vertex when the edge has no neighbour or more than one (non-manifold). Shared
/// means the same two vertex indices (below 2^31). Allocates scratch; build once per mesh, not
/// per frame.
/// Returns false (and writes nothing) when opposite.size() != indices.size() or
/// indices.size() % 3 != 0.
[[nodiscard]] bool build_opposite_vertices(std::span<const std::uint32_t> indices,
                                           std::span<std::uint32_t> opposite);
/// build_opposite_vertices() over the mesh welded by exact position (weld.hpp): two triangles
/// share an edge when its two corners have the same positions, whatever their indices (glTF splits
/// vertices at normal and UV seams, so a wall's panels and a box's hard edges would otherwise
/// have no neighbour and leave the pixels along them open). Each entry is the index of a vertex
/// at the neighbour's third position. Returns false (and writes nothing) on the sizes above or an
/// index outside `positions`.
[[nodiscard]] bool build_welded_opposite_vertices(std::span<const glm::vec3> positions,
                                                  std::span<const std::uint32_t> indices,
                                                  std::span<std::uint32_t> opposite);

/// Prepares a mesh for OcclusionBuffer::draw_convex(): succeeds when the mesh is closed and
/// consistently oriented once welded by exact position (every directed edge met once, and its
/// reverse once), with no degenerate triangle, and convex (every vertex on or inside every face
/// plane, decided exactly in integer arithmetic); then `vertices` receives the welded vertices and
/// `planes` three indices into them per distinct face plane (one of its triangles, turned
/// outward). False, with both outputs cleared, otherwise, and for meshes it cannot decide exactly
/// (coordinates spanning more than 2^16 in magnitude between the smallest and largest non-zero
/// one), more than 1024 triangles or 1024 welded vertices, or more than 32 distinct planes; such
/// meshes are drawn as triangles. Allocates: build once per mesh, not per frame.
[[nodiscard]] bool build_convex_occluder(std::span<const glm::vec3> positions,
                                         std::span<const std::uint32_t> indices,
                                         std::vector<glm::vec3>& vertices,
                                         std::vector<std::uint32_t>& planes);
/// As above, and `adjacent` one mask per plane: bit j of adjacent[k] set when planes k and j meet
/// along an edge of the mesh (for draw_convex(), which then tests only the silhouette's edges).
[[nodiscard]] bool build_convex_occluder(std::span<const glm::vec3> positions,
                                         std::span<const std::uint32_t> indices,
                                         std::vector<glm::vec3>& vertices, std::vector<std::uint32_t>& planes,
                                         std::vector<std::uint32_t>& adjacent);

/// Prepares a mesh of several separate closed convex solids (e.g. stacked boxes in one primitive)
/// for draw_convex(), one occluder per connected part (triangles joined through vertices at the
/// same exact position): succeeds when there are 2 to 16 parts and build_convex_occluder()
/// accepts every one; part i's vertices are [vertex_begin[i], vertex_begin[i + 1]) of
/// `vertices`, its plane triples [plane_begin[i], plane_begin[i + 1]) of `planes`, indexing that
/// part's vertices. False, with every output cleared (the begins to {0}), otherwise, and for
/// indices out of range or non-finite positions. Allocates: build once per mesh, not per frame.
[[nodiscard]] bool build_convex_parts(std::span<const glm::vec3> positions,
                                      std::span<const std::uint32_t> indices,
                                      std::vector<glm::vec3>& vertices, std::vector<std::uint32_t>& planes,
                                      std::vector<std::uint32_t>& vertex_begin,
                                      std::vector<std::uint32_t>& plane_begin);
/// As above, and `adjacent` one mask per plane triple (each part's, as build_convex_occluder()
/// gives them, in the order of `planes`).
[[nodiscard]] bool build_convex_parts(std::span<const glm::vec3> positions,
                                      std::span<const std::uint32_t> indices,
                                      std::vector<glm::vec3>& vertices, std::vector<std::uint32_t>& planes,
                                      std::vector<std::uint32_t>& vertex_begin,
                                      std::vector<std::uint32_t>& plane_begin,
                                      std::vector<std::uint32_t>& adjacent);

/// Counters of the draws since the last clear() (accumulated).
struct OccluderDrawStats {
  std::uint64_t triangles{0};      ///< Triangles submitted.
  std::uint64_t clipped{0};        ///< Triangles reaching in front of the near plane (drawn beyond it).
  std::uint64_t rejected{0};       ///< Outside the view volume, degenerate, or with bad indices.
  std::uint64_t hidden{0};         ///< Triangles and convex draws skipped: every tile they could
                                   ///< write was nearer already.
  std::uint64_t tiles_touched{0};  ///< 8 x 8 tiles rasterised.
  std::uint64_t union_draws{0};    ///< Draws whose union coverage was resolved.
  std::uint64_t union_pixels{0};   ///< Pixels proven covered by union coverage.
  std::uint64_t convex_draws{0};   ///< draw_convex() calls that drew.
};

/// Which coverage rules a draw applies (see the file comment).
enum class OccluderCoverage : std::uint8_t {
  automatic,       ///< Union coverage when the triangles are small on screen, else per triangle.
  triangles_only,  ///< Per triangle (and its edge neighbours) only.
  union_only,      ///< Union coverage only, whatever the triangle size (for a mesh whose
                   ///< triangles were drawn already in pieces, such as clusters).
};

/// A screen rectangle in pixels, inclusive on both ends (row 0 on top).
struct OcclusionRect {
  int x0{0};  ///< First column.
  int y0{0};  ///< First row.
  int x1{0};  ///< Last column.
  int y1{0};  ///< Last row.
};

/// A box projected for an occlusion test: its covering pixel rectangle and nearest depth.
struct ProjectedBox {
  OcclusionRect rect;        ///< Pixels its projection touches (corners in double), clamped.
  float nearest{0.0f};       ///< Smallest depth (clip w, or w' when orthographic) of its corners.
  float area{0.0f};          ///< On-screen part of its rectangle as a fraction of the screen.
  bool crosses_near{false};  ///< Some corner is at or before the near plane (never hidden).
  bool offscreen{false};     ///< The rectangle misses the screen.
};

/// Projects an AABB under clip = clip_from_world * (p, 1) for a width x height buffer, depth as
/// `mode` measures it. A box with a corner at depth <= near, or non-finite, crosses the near
/// plane. The eight corners come from one matrix product and the column sums scaled by the
/// extent, in double (exact products of the float inputs), so the rectangle holds exactly the
/// pixels the projection touches, up to a margin far above double rounding.
[[nodiscard]] ProjectedBox project_box(const glm::mat4& clip_from_world, const Aabb& box, float near,
                                       int width, int height,
                                       OcclusionProjection mode = OcclusionProjection::perspective) noexcept;

/// Conservative tiled farthest-depth occlusion buffer (see the file comment). Holds its scratch
/// between frames: after the first frames nothing is allocated. Not thread-safe for draws; const
/// queries may run from many threads.
class OcclusionBuffer {
 public:
  static constexpr int tile_size = 8;  ///< Tiles are 8 x 8 pixels.

  /// An empty 0 x 0 buffer.
  OcclusionBuffer();
  /// Sizes the buffer (allocates) and clears it; bad_argument outside 1..4096 per side.
  [[nodiscard]] RasterStatus resize(int width, int height, SimdLevel simd = SimdLevel::best);
  /// Starts a frame: every pixel empty (+infinity), counters reset, and the near plane (depth
  /// `near` > 0 as `mode` measures it: the near distance for perspective, 1/4 orthographic)
  /// and depth mode fixed for the draws and tests that follow. bad_argument for near <= 0.
  [[nodiscard]] RasterStatus begin(float near, OcclusionProjection mode = OcclusionProjection::perspective);
  /// Sizes the vertex scratch for meshes of up to `count` vertices (allocates), so that draws of
  /// such meshes allocate nothing.
  void reserve_vertices(std::size_t count);
  /// Sizes the union-coverage scratch for draws of up to `count` triangles (allocates), so that
  /// such draws allocate nothing.
  void reserve_triangles(std::size_t count);
  /// Width in pixels.
  [[nodiscard]] int width() const noexcept { return width_; }
  /// Height in pixels.
  [[nodiscard]] int height() const noexcept { return height_; }
  /// Kernel in use (never `best`).
  [[nodiscard]] SimdLevel simd() const noexcept { return simd_; }
  /// Near plane depth of the current frame.
  [[nodiscard]] float near_depth() const noexcept { return near_; }
  /// Depth mode of the current frame.
  [[nodiscard]] OcclusionProjection projection() const noexcept { return mode_; }

  /// Draws an indexed triangle list (model-space positions, 3 indices per triangle, either
  /// winding) with clip = clip_from_model * (p, 1). `opposite` is empty or the table of
  /// build_opposite_vertices() for `indices` (watertight coverage across shared edges).
  /// Triangles with an index out of range are skipped (counted as rejected); bad_index when
  /// indices.size() % 3 != 0 or opposite has the wrong size, non_finite_input for a non-finite
  /// matrix (nothing drawn either way). Union coverage needs `opposite` and a draw wholly
  /// beyond the near plane with every index in range. Allocates only for a mesh larger than any
  /// drawn before.
  [[nodiscard]] RasterStatus draw(const glm::mat4& clip_from_model, std::span<const glm::vec3> positions,
                                  std::span<const std::uint32_t> indices,
                                  std::span<const std::uint32_t> opposite = {},
                                  OccluderCoverage coverage = OccluderCoverage::automatic);
  /// Draws a convex occluder prepared by build_convex_occluder() (its `vertices` and `planes`,
  /// model space) with clip = clip_from_model * (p, 1), perspective frames only: each pixel square
  /// inside its projection is covered, with as depth bound the farthest depth over the square of
  /// its entry face. Exact where per-triangle coverage leaves cracks (shared edges and vertices):
  /// a view ray meets the solid exactly where its entry depth (the farthest of the front face
  /// planes) is no farther than its exit depth (the nearest of the back face planes), a test of
  /// affine functions of 1/depth, in double with the rounding bounded (docs/culling.md).
  /// Returns declined (drawing nothing) when a vertex lies at or before the near plane, the
  /// frame is orthographic, more than 8 faces face the eye, more than 16 edges bound the
  /// projection or the projection is degenerate: draw the mesh's triangles then.
  /// `adjacent` (optional, from build_convex_occluder(): one mask per plane) limits the edge tests
  /// to pairs of planes meeting along an edge, the silhouette's; without it every front-back pair
  /// of planes is tested (the same region, more tests). non_finite_input for a non-finite matrix,
  /// bad_index for planes not a multiple of 3, an index out of range or `adjacent` of another
  /// size. Allocates nothing.
  [[nodiscard]] RasterStatus draw_convex(const glm::mat4& clip_from_model,
                                         std::span<const glm::vec3> vertices,
                                         std::span<const std::uint32_t> planes,
                                         std::span<const std::uint32_t> adjacent = {});
  /// Draws clip-space triangles (3 consecutive vertices each, no adjacency); vertices are encoded
  /// for the frame's mode first. Non-finite triangles are skipped (counted as rejected).
  [[nodiscard]] RasterStatus draw_clip(std::span<const glm::vec4> clip);

  /// True when some pixel of `rect` (clamped to the buffer) may show a point at depth `nearest`:
  /// the rectangle is not proven hidden. An empty rectangle is hidden.
  [[nodiscard]] bool rect_visible(const OcclusionRect& rect, float nearest) const noexcept;
  /// Pixels of `rect` not proven hidden at depth `nearest`, counting up to `limit`.
  [[nodiscard]] std::uint32_t count_visible_pixels(const OcclusionRect& rect, float nearest,
                                                   std::uint32_t limit) const noexcept;
  /// False when the box is proven hidden (or off screen); true when it may be visible, always
  /// for a box crossing the near plane.
  [[nodiscard]] bool box_visible(const glm::mat4& clip_from_world, const Aabb& box) const noexcept;

  /// False when the box (world space; padded_image() pads a placed box for float rounding) is
  /// proven hidden: every pixel its exact projection touches, row by row, holds a depth nearer
  /// than its nearest corner. Tighter than box_visible() on a rectangle (a thin or rotated box
  /// covers a fraction of its rectangle). True when it may be visible, always for a corner at or
  /// before the near plane and for orthographic frames. Corners are projected in double.
  [[nodiscard]] bool parallelepiped_visible(const glm::mat4& clip_from_world,
                                            const Parallelepiped& box) const noexcept;
  /// False when every triangle (model-space `positions` and `indices`, as a float transform
  /// `world_from_model` places them: each vertex padded by 2^-18 of the magnitudes involved) is
  /// proven hidden: every pixel its projection touches, row by row, holds a depth nearer than the
  /// nearest point of its part in that row. Tighter than a box for a bent or slanted patch (a mesh cluster).
  /// True when one may be visible, always for a vertex at or before the near plane, an index out of range,
  /// non-finite input, orthographic frames and when no triangle reaches the screen (off screen is
  /// the frustum's business). Vertices are transformed in double.
  /// `skip_back_faces`: the triangles are part of a closed, consistently oriented, outward mesh
  /// (counter-clockwise seen from outside) and the eye is outside it; triangles facing away
  /// (beyond the float placement's reach) are then hidden by its own front faces and not tested.
  [[nodiscard]] bool triangles_visible(const glm::mat4& clip_from_world, const glm::mat4& world_from_model,
                                       std::span<const glm::vec3> positions,
                                       std::span<const std::uint32_t> indices,
                                       bool skip_back_faces = false) const noexcept;

  /// Farthest occluder depth of pixel (x, y): +infinity when empty or outside the buffer.
  [[nodiscard]] float depth_at(int x, int y) const noexcept;
  /// Copies the depth row-major into `out` (width * height floats); false on a size mismatch.
  bool read_depth(std::span<float> out) const noexcept;
  /// Counters since begin().
  [[nodiscard]] const OccluderDrawStats& stats() const noexcept { return stats_; }
  /// Bytes of storage held (capacity).
  [[nodiscard]] std::size_t capacity_bytes() const noexcept;

 private:
  // The first pixel of `rect` (tiles in row order) not proven hidden at depth `nearest`, as
  // count_visible_pixels() decides; false when there is none.
  bool find_visible_pixel(const OcclusionRect& rect, float nearest, int& x, int& y) const noexcept;
  // Clips, sets up and rasterises one triangle of encoded clip vertices; opposite[i] is the
  // neighbour's vertex across edge i where has_opposite[i].
  // relative_error: bound of each clip coordinate's relative error against the exact geometry.
  void draw_triangle(const glm::vec4* v, const glm::vec4* opposite, const bool* has_opposite,
                     double relative_error);
  // True when every tile over pixels [px0, px1] x [py0, py1] holds at its farthest pixel an
  // inverse depth of at least 1 / nearest_w (rounded up): a draw storing no more changes none.
  [[nodiscard]] bool hidden_behind(int px0, int py0, int px1, int py1, double nearest_w) const noexcept;
  // Tiles are cleared lazily: begin() marks them all clean (empty), and a draw writes a tile's
  // pixels empty the first time it touches it, so a frame pays for the tiles it draws, not for
  // the whole buffer. Readers treat a clean tile as empty.
  void touch_tile(std::size_t tile) noexcept {
    if (tile_dirty_[tile] == 0) clear_tile(tile);
  }
  // Writes tile `tile`'s pixels empty (0; +inf beyond the requested size) and marks it dirty.
  void clear_tile(std::size_t tile) noexcept;
  // draw_clip's perspective path: the float span fill, the reference for what it does not take
  // (occlusion_span_fill.cpp).
  void draw_spans(std::span<const glm::vec4> clip);
  // The clip vertex i of the current draw (draw_matrix_), transformed on first use (stamped).
  const glm::vec4& transformed(std::span<const glm::vec3> positions, std::uint32_t i);
  // Union coverage of one draw (occlusion_union.cpp; under draw_matrix_); `forced` skips the
  // small-triangle test. Returns whether it was applied.
  bool draw_union(std::span<const glm::vec3> positions, std::span<const std::uint32_t> indices,
                  std::span<const std::uint32_t> opposite, bool forced);

  int width_{0}, height_{0};
  int tiles_x_{0}, tiles_y_{0};
  SimdLevel simd_{SimdLevel::scalar};
  float near_{1.0f};
  OcclusionProjection mode_{OcclusionProjection::perspective};
  // Inverse depth 1/D per pixel (0 = empty, +inf outside the requested size), tile-major: tile
  // (tx, ty) holds 64 floats, row-major inside. Larger = nearer, so draws combine with max.
  std::vector<float> inverse_depth_;
  std::vector<float> tile_min_;           // per tile: minimum inverse depth (its farthest pixel)
  std::vector<std::uint8_t> tile_dirty_;  // per tile: its pixels were written this frame
  std::vector<glm::vec4> clip_;           // scratch: transformed vertices of the current draw
  glm::dmat4 draw_matrix_{1.0};           // the current draw's matrix, in double (exact)
  std::vector<std::uint32_t> stamp_;      // per vertex: the draw that transformed it into clip_
  std::uint32_t draw_stamp_{0};
  // Union coverage scratch (occlusion_union.cpp): per row width + 1 winding deltas, per pixel a
  // contour flag, per tile the depth bound; sized by resize(), cleared per draw over its box.
  std::vector<std::int32_t> union_winding_;
  std::vector<std::uint8_t> union_dirty_;
  std::vector<float> union_bound_;        // per pixel: 1 / farthest depth of the union triangles over it
  std::vector<glm::dvec2> union_screen_;  // per vertex: screen position (pixels)
  std::vector<std::uint32_t> union_screen_stamp_;  // per vertex: the draw that projected it
  std::vector<std::uint8_t> union_side_;           // per triangle: screen orientation
  OccluderDrawStats stats_;
};

}  // namespace cullkit
