#version 450
// Cull pass 3: one draw per run, in item order, at commands[command_base + the runs before it]: the run's
// tiles' triangles of the tiled index buffer, one instance whose first_instance is the instance's index.
#extension GL_GOOGLE_include_directive : require
#include "cull.glsl"

layout(local_size_x = MCGIM_CULL_GROUP) in;
shared uint s_scan[MCGIM_CULL_GROUP];

void main() {
  uint g = gl_WorkGroupID.x, i = gl_LocalInvocationID.x;
  uint k = g * MCGIM_CULL_GROUP + i;
  bool start = runStart(k);
  s_scan[i] = start ? 1u : 0u;
  barrier();
  for (uint stride = 1u; stride < MCGIM_CULL_GROUP; stride <<= 1u) {
    uint add = i >= stride ? s_scan[i - stride] : 0u;
    barrier();
    s_scan[i] += add;
    barrier();
  }
  if (!start) return;
  uint slot = p.command_base + offsets[p.group_base + g].x + s_scan[i] - 1u;
  uint last = k, instance_end = (k / p.tile_count + 1u) * p.tile_count;
  while (last + 1u < instance_end && flags[p.item_base + last + 1u] != 0u) ++last;
  GpuTile first_tile = tiles[k % p.tile_count], last_tile = tiles[last % p.tile_count];
  DrawIndexedIndirect draw;
  draw.index_count = last_tile.first_index + last_tile.index_count - first_tile.first_index;
  draw.instance_count = 1u;
  draw.first_index = first_tile.first_index;
  draw.vertex_offset = 0;
  draw.first_instance = lists[p.list_offset + k / p.tile_count] & ~kListConeAllowed;
  commands[slot] = draw;
}
