#version 450
// Tile pass 2 (one workgroup): tiles[t].first_index = the exclusive prefix sum of the index counts;
// total_indices = their sum.
#extension GL_GOOGLE_include_directive : require
#include "tile.glsl"

layout(local_size_x = MCGIM_SCAN_GROUP) in;
shared uint s_scan[MCGIM_SCAN_GROUP];

void main() {
  uint i = gl_LocalInvocationID.x;
  uint per = (p.tile_count + MCGIM_SCAN_GROUP - 1u) / MCGIM_SCAN_GROUP;
  uint begin = min(i * per, p.tile_count), end = min(begin + per, p.tile_count);
  uint sum = 0u;
  for (uint t = begin; t < end; ++t) sum += tiles[t].index_count;
  s_scan[i] = sum;
  barrier();
  for (uint stride = 1u; stride < MCGIM_SCAN_GROUP; stride <<= 1u) {
    uint add = i >= stride ? s_scan[i - stride] : 0u;
    barrier();
    s_scan[i] += add;
    barrier();
  }
  uint running = s_scan[i] - sum;
  for (uint t = begin; t < end; ++t) {
    tiles[t].first_index = running;
    running += tiles[t].index_count;
  }
  if (i == MCGIM_SCAN_GROUP - 1u) total_indices = s_scan[i];
}
