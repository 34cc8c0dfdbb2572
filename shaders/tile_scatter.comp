#version 450
// Tile pass 3, one workgroup per tile: its real triangles, in quad row-major order, copied to
// tiled_indices[first_index ...].
#extension GL_GOOGLE_include_directive : require
#include "tile.glsl"

layout(local_size_x = MCGIM_TILE_QUADS * MCGIM_TILE_QUADS) in;
shared uint s_scan[kTileInvocations];

void main() {
  uint t = gl_WorkGroupID.x, i = gl_LocalInvocationID.x;
  uint q = tileQuad(t, i);
  uint count = q == 0xFFFFFFFFu ? 0u : uint(realTriangle(q, 0u)) + uint(realTriangle(q, 1u));
  s_scan[i] = count;
  barrier();
  for (uint stride = 1u; stride < kTileInvocations; stride <<= 1u) {
    uint add = i >= stride ? s_scan[i - stride] : 0u;
    barrier();
    s_scan[i] += add;
    barrier();
  }
  uint out_index = tiles[t].first_index + 3u * (s_scan[i] - count);
  for (uint k = 0u; k < 2u && q != 0xFFFFFFFFu; ++k) {
    if (!realTriangle(q, k)) continue;
    uint base = q * kIndicesPerQuad + 3u * k;
    for (uint j = 0u; j < 3u; ++j) tiled_indices[out_index + j] = fixed_indices[base + j];
    out_index += 3u;
  }
}
