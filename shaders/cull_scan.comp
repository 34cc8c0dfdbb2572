#version 450
// Cull pass 2 (one workgroup): the workgroups' exclusive prefix sums and the batch's totals (its draw count).
#extension GL_GOOGLE_include_directive : require
#include "cull.glsl"

layout(local_size_x = MCGIM_SCAN_GROUP) in;
shared uvec3 s_scan[MCGIM_SCAN_GROUP];

void main() {
  uint i = gl_LocalInvocationID.x;
  uint group_count = (p.item_count + MCGIM_CULL_GROUP - 1u) / MCGIM_CULL_GROUP;
  uint per = (group_count + MCGIM_SCAN_GROUP - 1u) / MCGIM_SCAN_GROUP;
  uint begin = min(i * per, group_count), end = min(begin + per, group_count);
  uvec3 sum = uvec3(0u);
  for (uint g = begin; g < end; ++g) sum += groups[p.group_base + g].xyz;
  s_scan[i] = sum;
  barrier();
  for (uint stride = 1u; stride < MCGIM_SCAN_GROUP; stride <<= 1u) {
    uvec3 add = i >= stride ? s_scan[i - stride] : uvec3(0u);
    barrier();
    s_scan[i] += add;
    barrier();
  }
  uvec3 running = s_scan[i] - sum;
  for (uint g = begin; g < end; ++g) {
    offsets[p.group_base + g] = uvec4(running, 0u);
    running += groups[p.group_base + g].xyz;
  }
  if (i == MCGIM_SCAN_GROUP - 1u) {
    CullCounts c;
    c.draws = s_scan[i].x;
    c.tiles = s_scan[i].y;
    c.triangles = s_scan[i].z;
    c.groups = group_count;
    counts[p.count_index] = c;
  }
}
