#version 450
// Cull pass 1: each item's visibility word, and per workgroup the runs starting in it, the surviving tiles
// and their triangles.
#extension GL_GOOGLE_include_directive : require
#include "cull.glsl"

layout(local_size_x = MCGIM_CULL_GROUP) in;
shared uvec3 s_sum[MCGIM_CULL_GROUP];

void main() {
  uint g = gl_WorkGroupID.x, i = gl_LocalInvocationID.x;
  uint k = g * MCGIM_CULL_GROUP + i;
  uvec3 mine = uvec3(0u);
  if (k < p.item_count) {
    bool visible = itemVisible(k);
    flags[p.item_base + k] = visible ? 1u : 0u;
    bool start = visible && (k % p.tile_count == 0u || !itemVisible(k - 1u));
    mine = uvec3(start ? 1u : 0u, visible ? 1u : 0u, visible ? tiles[k % p.tile_count].index_count / 3u : 0u);
  }
  s_sum[i] = mine;
  barrier();
  for (uint stride = MCGIM_CULL_GROUP / 2u; stride > 0u; stride >>= 1u) {
    if (i < stride) s_sum[i] += s_sum[i + stride];
    barrier();
  }
  if (i == 0u) groups[p.group_base + g] = uvec4(s_sum[0], 0u);
}
