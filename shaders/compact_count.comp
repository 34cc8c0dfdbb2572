#version 450
// Compaction pass 1: chunk_counts[c] = the real triangles of chunk c.
#extension GL_GOOGLE_include_directive : require
#include "compact.glsl"

layout(local_size_x = MCGIM_COMPACT_GROUP) in;
shared uint s_sum[MCGIM_COMPACT_GROUP];

void main() {
  uint c = gl_WorkGroupID.x;
  uint i = gl_LocalInvocationID.x;
  s_sum[i] = invocationTriangles(c * kChunkQuads + i * MCGIM_COMPACT_QUADS);
  barrier();
  for (uint stride = MCGIM_COMPACT_GROUP / 2u; stride > 0u; stride >>= 1u) {
    if (i < stride) s_sum[i] += s_sum[i + stride];
    barrier();
  }
  if (i == 0u) chunk_counts[c] = s_sum[0];
}
