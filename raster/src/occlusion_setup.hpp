#pragma once
// Internal: what the occlusion buffer's tile kernels consume. A triangle (or a clipped convex
// polygon) is set up once in double precision into float edge and plane functions over integer
// pixel coordinates (px, py) whose rounding margins are already folded in:
//  * an edge value a px + b py + c >= 0 proves the WHOLE pixel square [px, px+1] x [py, py+1]
//    inside that edge (the constant is taken at the square's worst corner, minus a bound of the
//    float evaluation error);
//  * a plane value max(p px + q py + r, floor) is a lower bound of 1/depth over the square
//    (worst corner minus an error bound; floor = the smallest vertex 1/depth, a lower bound over
//    the whole triangle).
// Kernels evaluate e = (a * x + b * y) + c and i = max((p * x + q * y) + r, floor) in exactly
// this order (no FMA), so the scalar, SSE4.1, AVX2 and AVX-512 kernels give the same bits.
#include <cstdint>

namespace cullkit::detail {

/// A float edge function; see the file comment.
struct OcclusionEdge {
  float a, b, c;
};

/// A float lower bound of inverse depth; see the file comment.
struct OcclusionPlane {
  float p, q, r, floor;
};

/// The neighbour across one edge: its two other edges and its plane.
struct OcclusionNeighbour {
  OcclusionEdge f1, f2;
  OcclusionPlane plane;
};

/// Maximum edges of a set-up polygon (a triangle clipped by the near plane and four guard-band
/// planes has at most 3 + 5).
inline constexpr int occlusion_max_edges = 8;

/// One triangle or clipped convex polygon ready for the tile kernels.
struct OcclusionTriangle {
  int edge_count{0};
  OcclusionEdge edge[occlusion_max_edges];
  // Per edge: index into `neighbour`, or -1 (no neighbour: the edge bounds the coverage).
  std::int8_t neighbour_of_edge[occlusion_max_edges];
  OcclusionNeighbour neighbour[3];
  OcclusionPlane plane;
};

/// Most faces of a convex occluder that may face the eye, and most (front, back) face pairs.
inline constexpr int occlusion_convex_max_fronts = 8;
inline constexpr int occlusion_convex_max_edges = 16;

/// A convex occluder set up for one view (OcclusionBuffer::draw_convex): a pixel square is
/// covered when the smallest front plane value is > 0 and every edge (a front plane minus a back
/// plane, normalised) is >= 0; its value is then max(the smallest front plane value, floor).
struct OcclusionConvex {
  int front_count{0};
  OcclusionPlane front[occlusion_convex_max_fronts];  // lower bounds of 1/depth (floor unused)
  int edge_count{0};
  OcclusionEdge edge[occlusion_convex_max_edges];
  float floor{0.0f};  // 1 / (farthest vertex depth), rounded down
};

/// Convex tile kernel: rasterises `cv` into one 8 x 8 tile at (x0, y0), testing only the edges
/// whose bit is set in `active_edges`, combining with max into `tile`; returns the tile's new
/// minimum inverse depth.
using OcclusionConvexKernel = float (*)(const OcclusionConvex& cv, std::uint32_t active_edges, int x0, int y0,
                                        float* tile);
float occlusion_convex_tile_scalar(const OcclusionConvex& cv, std::uint32_t active_edges, int x0, int y0,
                                   float* tile);
float occlusion_convex_tile_sse41(const OcclusionConvex& cv, std::uint32_t active_edges, int x0, int y0,
                                  float* tile);
float occlusion_convex_tile_avx2(const OcclusionConvex& cv, std::uint32_t active_edges, int x0, int y0,
                                 float* tile);
float occlusion_convex_tile_avx512(const OcclusionConvex& cv, std::uint32_t active_edges, int x0, int y0,
                                   float* tile);

/// Tile kernel: rasterises `tri` into one 8 x 8 tile whose top-left pixel is (x0, y0), testing
/// only the edges whose bit is set in `active_edges` (the others contain the whole tile), and
/// combining with max into `tile` (64 inverse depths, row-major). Returns the tile's new
/// minimum inverse depth.
using OcclusionTileKernel = float (*)(const OcclusionTriangle& tri, std::uint32_t active_edges, int x0,
                                      int y0, float* tile);

/// Scalar reference kernel.
float occlusion_tile_scalar(const OcclusionTriangle& tri, std::uint32_t active_edges, int x0, int y0,
                            float* tile);
/// SSE4.1 kernel (compiled with -msse4.1; only call when cpu_has_sse41()).
float occlusion_tile_sse41(const OcclusionTriangle& tri, std::uint32_t active_edges, int x0, int y0,
                           float* tile);
/// AVX2 kernel (compiled with -mavx2; only call when cpu_has_avx2()).
float occlusion_tile_avx2(const OcclusionTriangle& tri, std::uint32_t active_edges, int x0, int y0,
                          float* tile);
/// AVX-512 kernel (compiled with -mavx512f; only call when cpu_has_avx512()).
float occlusion_tile_avx512(const OcclusionTriangle& tri, std::uint32_t active_edges, int x0, int y0,
                            float* tile);

}  // namespace cullkit::detail
