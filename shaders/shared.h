// Structs and constants shared by the engine (C++) and the shaders (GLSL, std430 / push-constant layout).
// Every struct is written once here; C++ checks its size and offsets with static_assert, so a layout change
// that C++ and GLSL would see differently does not compile.
#ifndef MCGIM_SHADERS_SHARED_H
#define MCGIM_SHADERS_SHARED_H

#ifdef __cplusplus
#include <cstddef>
#include <cstdint>
namespace mcgim::gpu {
using uint = uint32_t;
struct vec3 {
  float x, y, z;
};
struct vec4 {
  float x, y, z, w;
};
struct mat4 {
  float m[16];
};  // column-major, as GLSL
#define MCGIM_CONST constexpr
#else
#define MCGIM_CONST const
#endif

// Workgroup of expand.comp: one invocation per sample (x, y); the invocation also emits quad (x, y).
#define MCGIM_EXPAND_GROUP_X 16
#define MCGIM_EXPAND_GROUP_Y 8

// Compaction (compact_count.comp, compact_scan.comp, compact_scatter.comp): a chunk of
// MCGIM_COMPACT_GROUP * MCGIM_COMPACT_QUADS quads per workgroup; one scan workgroup of MCGIM_SCAN_GROUP.
#define MCGIM_COMPACT_GROUP 256
#define MCGIM_COMPACT_QUADS 4
#define MCGIM_SCAN_GROUP 1024

// Tiles (tile_*.comp): MCGIM_TILE_QUADS × MCGIM_TILE_QUADS quads, one workgroup of that many invocations
// each. Culling (cull_*.comp): MCGIM_CULL_GROUP (instance, tile) items a workgroup; one scan workgroup of
// MCGIM_SCAN_GROUP.
#define MCGIM_TILE_QUADS 8
#define MCGIM_CULL_GROUP 256

MCGIM_CONST uint kGpuUndefinedChart = 0xFFFFFFFFu;
MCGIM_CONST uint kIndicesPerQuad = 6u;

// Vertex flags.
MCGIM_CONST uint kVertexSeam = 1u;  // the position equals that of a sample of another chart (§4.5 unified)

// Render modes (DrawParams::mode).
MCGIM_CONST uint kModeShaded = 0u;
MCGIM_CONST uint kModeCharts = 1u;
MCGIM_CONST uint kModeNormals = 2u;
MCGIM_CONST uint kModeWireframe = 3u;  // shaded fill; the line pass draws kModeWireLines
MCGIM_CONST uint kModeSeams = 4u;
MCGIM_CONST uint kModeWireLines = 5u;
MCGIM_CONST uint kModeTexture = 6u;       // mesh_texture.frag: texture albedo, headlight
MCGIM_CONST uint kModeTextureUnlit = 7u;  // mesh_texture.frag: the texel colour alone
MCGIM_CONST uint kModeNormalMap = 8u;     // mesh_texture.frag: the texel as the shading normal (rgb·2 − 1)

// One vertex per sample, vertex i = sample i = y*width + x. Undefined samples keep NaN positions and
// chart kGpuUndefinedChart; the vertex shader moves them outside the clip volume.
struct GpuVertex {
  vec3 position;
  uint chart;
  vec3 normal;  // §3 central differences, zero where undefined or degenerate
  uint flags;
};

// Push constants of expand.comp and expand_q16.comp. The dispatch covers sample rows [row_begin, row_end);
// vertex_base and index_base are element offsets into the bound (aligned) buffer ranges of vertex
// row_begin*width and of quad row_begin*(width-1). expand_q16.comp: position = quantization.xyz (the
// origin) + code * quantization.w (the step).
struct ExpandParams {
  uint width;
  uint height;
  uint row_begin;
  uint row_end;
  uint vertex_base;
  uint index_base;
  uint pad0;
  uint pad1;
  vec4 quantization;
};

// Push constants of the compaction passes.
struct CompactParams {
  uint quad_count;   // (W-1)*(H-1)
  uint chunk_count;  // ceil(quad_count / (MCGIM_COMPACT_GROUP * MCGIM_COMPACT_QUADS))
  uint pad0;
  uint pad1;
};

// VkDrawIndexedIndirectCommand, written by compact_scan.comp.
struct DrawIndexedIndirect {
  uint index_count;
  uint instance_count;
  uint first_index;
  int vertex_offset;
  uint first_instance;
};

// One tile of an expanded MCGIM (tile_bounds.comp, tile_scan.comp), in the model's frame. Its triangles are
// indices [first_index, first_index + index_count) of the tiled index buffer. Empty tiles (index_count 0)
// have radius −1. cone.w = cos of the half-angle of a cone about cone.xyz holding every outward unit
// triangle normal; kNoCone when no cone under 90° does, or the surface's outside is unknown.
struct GpuTile {
  vec4 sphere;  // centre xyz, radius w: every vertex of the tile's triangles is inside
  vec4 cone;
  uint first_index;
  uint index_count;
  uint pad0;
  uint pad1;
};

// Push constants of the tile passes. orientation: +1 when the triangles' counter-clockwise normals point
// out of a closed surface, −1 when they point in, 0 when the surface is not closed (no cones).
struct TileParams {
  uint width;
  uint height;
  uint tiles_x;
  uint tile_count;
  float orientation;
  uint pad0;
  uint pad1;
  uint pad2;
};

// An instance of a scene: p ↦ rotate(rotation, scale · p) + translation; normals rotate.
struct GpuInstance {
  vec4 rotation;           // unit quaternion x, y, z, w
  vec4 translation_scale;  // translation xyz, uniform scale w
};

// Cull item flags (CullParams::flags) and the per-item visibility words of cull_count.comp.
MCGIM_CONST uint kCullFrustum = 1u;    // drop tiles whose sphere is outside a plane of the view frustum
MCGIM_CONST uint kCullCone = 2u;       // drop tiles that face away (cone test), for instances that allow it
MCGIM_CONST uint kCullFaces = 4u;      // the rasterizer drops the back faces of those instances (engine only)
MCGIM_CONST uint kCullOcclusion = 8u;  // drop tiles behind the depth of the frame before (OcclusionView)
MCGIM_CONST uint kListConeAllowed = 0x80000000u;  // bit of an instance-list entry: the cone test may drop its tiles
MCGIM_CONST float kNoCone = 2.0;

// Push constants of cull_count.comp / cull_scan.comp / cull_scatter.comp for one batch: items
// [0, item_count) = instance list entries list[list_offset + k / tile_count] × tiles k % tile_count, their
// words at flags[item_base + k], workgroup g's sums at groups[group_base + g], their draws at
// commands[command_base ...], the batch's totals at counts[count_index].
struct CullParams {
  mat4 view_proj;
  vec4 eye;  // xyz; w unused
  uint item_count;
  uint tile_count;
  uint list_offset;
  uint item_base;
  uint group_base;
  uint command_base;
  uint count_index;
  uint flags;
};

// Binding 9 of cull.glsl: the frame whose depth the pyramid (binding 8, R32F, level k texel = the farthest
// depth of 2^(k+1) × 2^(k+1) depth pixels, the last of a row or column also the pixels left over) holds.
// valid 0: none yet, nothing is occluded.
struct OcclusionView {
  mat4 view_proj;
  vec4 size;  // depth attachment width, height; pyramid level 0 width, height
  uint levels;
  uint valid;
  uint pad0;
  uint pad1;
};

// Push constants of depth_pyramid.comp: a level (dst = max(1, floor(src / 2)) per side) from the level or depth
// attachment below it (src_width × src_height); texel (x, y) takes the largest of source texels
// [2x, 2x+2) × [2y, 2y+2), the last column and row also those left over.
struct PyramidParams {
  uint src_width;
  uint src_height;
  uint dst_width;
  uint dst_height;
  uint samples;  // depth_pyramid_ms.comp: samples a pixel of the source
  uint pad0;
  uint pad1;
  uint pad2;
};
#define MCGIM_PYRAMID_GROUP 8

// Totals of one batch (cull_scan.comp): draws = the indirect draw count (runs of consecutive surviving tiles
// of one instance, each one draw), tiles and triangles surviving.
struct CullCounts {
  uint draws;
  uint tiles;
  uint triangles;
  uint groups;
};

// Push constants of mesh.vert / mesh.frag and the texture modes (mesh_texture*.vert, mesh_texture.frag).
struct DrawParams {
  mat4 view_proj;
  vec4 eye;    // camera position (world), w unused
  vec4 color;  // line colour of kModeWireLines; rgb of the seam highlight otherwise
  uint mode;
  uint chart_count;
  uint grid_width;      // mesh_texture.vert: vertex i is grid point (i % grid_width, i / grid_width)
  uint max_anisotropy;  // mesh_texture.frag: at most this many trilinear taps a pixel (1: the sampler's filter alone)
  vec4 texture_map;     // mesh_texture.vert: uv = grid * texture_map.xy + texture_map.zw
};

#ifdef __cplusplus
static_assert(sizeof(GpuVertex) == 32 && offsetof(GpuVertex, chart) == 12 && offsetof(GpuVertex, normal) == 16 &&
              offsetof(GpuVertex, flags) == 28);
static_assert(sizeof(ExpandParams) == 48 && offsetof(ExpandParams, quantization) == 32);
static_assert(sizeof(CompactParams) == 16);
static_assert(sizeof(DrawIndexedIndirect) == 20);
static_assert(sizeof(DrawParams) == 128 && offsetof(DrawParams, eye) == 64 && offsetof(DrawParams, color) == 80 &&
              offsetof(DrawParams, mode) == 96 && offsetof(DrawParams, chart_count) == 100 &&
              offsetof(DrawParams, grid_width) == 104 && offsetof(DrawParams, max_anisotropy) == 108 &&
              offsetof(DrawParams, texture_map) == 112);
static_assert(sizeof(GpuTile) == 48 && offsetof(GpuTile, first_index) == 32);
static_assert(sizeof(TileParams) == 32);
static_assert(sizeof(GpuInstance) == 32);
static_assert(sizeof(CullParams) == 112 && offsetof(CullParams, eye) == 64 && offsetof(CullParams, item_count) == 80);
static_assert(sizeof(CullCounts) == 16);
static_assert(sizeof(OcclusionView) == 96 && offsetof(OcclusionView, size) == 64 &&
              offsetof(OcclusionView, levels) == 80);
static_assert(sizeof(PyramidParams) == 32);
static_assert(sizeof(DrawParams) <= 128, "push constants: 128 bytes guaranteed");
}  // namespace mcgim::gpu
#endif

#undef MCGIM_CONST
#endif  // MCGIM_SHADERS_SHARED_H
