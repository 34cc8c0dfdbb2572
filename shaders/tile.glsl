// Bindings and helpers of the tile passes: the expanded MCGIM (expand.comp's vertices and fixed layout) in;
// per tile of MCGIM_TILE_QUADS² quads its bounds, normal cone and triangles (packed, tile after tile, each
// tile's in quad row-major order) out. Deterministic: fixed reduction trees, integer scans, no atomics.
#ifndef MCGIM_SHADERS_TILE_GLSL
#define MCGIM_SHADERS_TILE_GLSL
#include "shared.h"

layout(std430, set = 0, binding = 0) readonly buffer Vertices { GpuVertex vertices[]; };
layout(std430, set = 0, binding = 1) readonly buffer Fixed { uint fixed_indices[]; };
layout(std430, set = 0, binding = 2) buffer Tiles { GpuTile tiles[]; };
layout(std430, set = 0, binding = 3) writeonly buffer Tiled { uint tiled_indices[]; };
layout(std430, set = 0, binding = 4) writeonly buffer Total { uint total_indices; };
layout(push_constant) uniform Push { TileParams p; };

const uint kTileInvocations = MCGIM_TILE_QUADS * MCGIM_TILE_QUADS;

// The fixed-layout quad of invocation `local` of tile `tile`, or 0xFFFFFFFF outside the grid's quads.
uint tileQuad(uint tile, uint local) {
  uint tx = tile % p.tiles_x, ty = tile / p.tiles_x;
  uint qx = tx * MCGIM_TILE_QUADS + local % MCGIM_TILE_QUADS;
  uint qy = ty * MCGIM_TILE_QUADS + local / MCGIM_TILE_QUADS;
  if (qx + 1u >= p.width || qy + 1u >= p.height) return 0xFFFFFFFFu;
  return qy * (p.width - 1u) + qx;
}

// Triangle k (0 or 1) of quad q is real unless expand.comp filled it with (u, u, u).
bool realTriangle(uint q, uint k) {
  uint base = q * kIndicesPerQuad + 3u * k;
  return fixed_indices[base] != fixed_indices[base + 1u];
}
#endif
