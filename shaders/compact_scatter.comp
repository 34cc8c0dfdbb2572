#version 450
// Compaction pass 3: each invocation copies the real triangles of its quads to
// chunk_offsets[chunk] + (triangles of the chunk's earlier invocations), keeping the quad order.
#extension GL_GOOGLE_include_directive : require
#include "compact.glsl"

layout(local_size_x = MCGIM_COMPACT_GROUP) in;
shared uint s_scan[MCGIM_COMPACT_GROUP];

void main() {
  uint c = gl_WorkGroupID.x;
  uint i = gl_LocalInvocationID.x;
  uint first = c * kChunkQuads + i * MCGIM_COMPACT_QUADS;
  uint mine = invocationTriangles(first);
  s_scan[i] = mine;
  barrier();
  for (uint stride = 1u; stride < MCGIM_COMPACT_GROUP; stride <<= 1u) {
    uint add = i >= stride ? s_scan[i - stride] : 0u;
    barrier();
    s_scan[i] += add;
    barrier();
  }
  uint out_triangle = chunk_offsets[c] + s_scan[i] - mine;
  for (uint j = 0u; j < MCGIM_COMPACT_QUADS; ++j) {
    uint q = first + j;
    if (q >= p.quad_count) break;
    for (uint k = 0u; k < 2u; ++k) {
      if (!realTriangle(q, k)) continue;
      uint src = q * kIndicesPerQuad + 3u * k;
      compact_indices[3u * out_triangle] = fixed_indices[src];
      compact_indices[3u * out_triangle + 1u] = fixed_indices[src + 1u];
      compact_indices[3u * out_triangle + 2u] = fixed_indices[src + 2u];
      ++out_triangle;
    }
  }
}
