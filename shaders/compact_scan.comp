#version 450
// Compaction pass 2 (one workgroup): chunk_offsets = exclusive prefix sum of chunk_counts, and the indirect
// draw of all real triangles.
#extension GL_GOOGLE_include_directive : require
#include "compact.glsl"

layout(local_size_x = MCGIM_SCAN_GROUP) in;
shared uint s_scan[MCGIM_SCAN_GROUP];

void main() {
  uint i = gl_LocalInvocationID.x;
  uint per = (p.chunk_count + MCGIM_SCAN_GROUP - 1u) / MCGIM_SCAN_GROUP;
  uint begin = min(i * per, p.chunk_count), end = min(begin + per, p.chunk_count);
  uint sum = 0u;
  for (uint c = begin; c < end; ++c) sum += chunk_counts[c];
  s_scan[i] = sum;
  barrier();
  // Hillis-Steele inclusive scan.
  for (uint stride = 1u; stride < MCGIM_SCAN_GROUP; stride <<= 1u) {
    uint add = i >= stride ? s_scan[i - stride] : 0u;
    barrier();
    s_scan[i] += add;
    barrier();
  }
  uint running = s_scan[i] - sum;
  for (uint c = begin; c < end; ++c) {
    chunk_offsets[c] = running;
    running += chunk_counts[c];
  }
  if (i == MCGIM_SCAN_GROUP - 1u) {
    indirect.index_count = 3u * s_scan[i];
    indirect.instance_count = 1u;
    indirect.first_index = 0u;
    indirect.vertex_offset = 0;
    indirect.first_instance = 0u;
  }
}
