// Bindings shared by the three compaction passes: the fixed 6-indices-per-quad layout of expand.comp in,
// the triangles without fillers out, in the same order (deterministic: integer sums and scans, no atomics).
#ifndef MCGIM_SHADERS_COMPACT_GLSL
#define MCGIM_SHADERS_COMPACT_GLSL
#include "shared.h"

layout(std430, set = 0, binding = 0) readonly buffer Fixed { uint fixed_indices[]; };
layout(std430, set = 0, binding = 1) buffer ChunkCounts { uint chunk_counts[]; };    // triangles per chunk
layout(std430, set = 0, binding = 2) buffer ChunkOffsets { uint chunk_offsets[]; };  // exclusive prefix
layout(std430, set = 0, binding = 3) writeonly buffer Compact { uint compact_indices[]; };
layout(std430, set = 0, binding = 4) writeonly buffer Indirect { DrawIndexedIndirect indirect; };
layout(push_constant) uniform Push { CompactParams p; };

const uint kChunkQuads = MCGIM_COMPACT_GROUP * MCGIM_COMPACT_QUADS;

// Triangle k (0 or 1) of quad q is real unless expand.comp filled it with (u, u, u).
bool realTriangle(uint q, uint k) {
  uint base = q * kIndicesPerQuad + 3u * k;
  return fixed_indices[base] != fixed_indices[base + 1u];
}

// Triangles of this invocation's quads [first, first + MCGIM_COMPACT_QUADS) ∩ [0, quad_count).
uint invocationTriangles(uint first) {
  uint n = 0u;
  for (uint j = 0u; j < MCGIM_COMPACT_QUADS; ++j) {
    uint q = first + j;
    if (q < p.quad_count) n += uint(realTriangle(q, 0u)) + uint(realTriangle(q, 1u));
  }
  return n;
}
#endif
