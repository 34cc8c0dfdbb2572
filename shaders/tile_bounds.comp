#version 450
// Tile pass 1, one workgroup per tile: its triangle count, bounding sphere (centre of the vertices' box,
// radius the largest distance to a vertex, widened by a relative 1e-5 against rounding) and normal cone
// (axis the normalized sum of the outward unit triangle normals, cone.w the smallest cosine to the axis
// less 1e-4, kNoCone at or under 0.01).
#extension GL_GOOGLE_include_directive : require
#include "tile.glsl"

layout(local_size_x = MCGIM_TILE_QUADS * MCGIM_TILE_QUADS) in;
shared vec3 s_lo[kTileInvocations];
shared vec3 s_hi[kTileInvocations];
shared vec3 s_sum[kTileInvocations];
shared uint s_count[kTileInvocations];
shared float s_min[kTileInvocations];

vec3 unitNormal(vec3 a, vec3 b, vec3 c) {
  precise vec3 u = b - a;
  precise vec3 v = c - a;
  precise vec3 n = vec3(u.y * v.z - u.z * v.y, u.z * v.x - u.x * v.z, u.x * v.y - u.y * v.x);
  precise float l2 = (n.x * n.x + n.y * n.y) + n.z * n.z;
  if (!(l2 > 0.0)) return vec3(0.0);
  precise vec3 unit = n / sqrt(l2);
  return unit;
}

void main() {
  uint t = gl_WorkGroupID.x, i = gl_LocalInvocationID.x;
  uint q = tileQuad(t, i);
  vec3 lo = vec3(uintBitsToFloat(0x7F800000u)), hi = -lo, sum = vec3(0.0);
  vec3 normals[2] = vec3[2](vec3(0.0), vec3(0.0));
  uint count = 0u;
  for (uint k = 0u; k < 2u && q != 0xFFFFFFFFu; ++k) {
    if (!realTriangle(q, k)) continue;
    uint base = q * kIndicesPerQuad + 3u * k;
    vec3 a = vertices[fixed_indices[base]].position, b = vertices[fixed_indices[base + 1u]].position;
    vec3 c = vertices[fixed_indices[base + 2u]].position;
    lo = min(lo, min(a, min(b, c)));
    hi = max(hi, max(a, max(b, c)));
    normals[count] = unitNormal(a, b, c) * p.orientation;
    sum += normals[count];
    ++count;
  }
  s_lo[i] = lo;
  s_hi[i] = hi;
  s_sum[i] = sum;
  s_count[i] = count;
  barrier();
  for (uint stride = kTileInvocations / 2u; stride > 0u; stride >>= 1u) {
    if (i < stride) {
      s_lo[i] = min(s_lo[i], s_lo[i + stride]);
      s_hi[i] = max(s_hi[i], s_hi[i + stride]);
      s_sum[i] = s_sum[i] + s_sum[i + stride];
      s_count[i] += s_count[i + stride];
    }
    barrier();
  }
  uint total = s_count[0];
  vec3 centre = 0.5 * (s_lo[0] + s_hi[0]);
  float l2 = dot(s_sum[0], s_sum[0]);
  vec3 axis = l2 > 0.0 ? s_sum[0] / sqrt(l2) : vec3(0.0);
  barrier();
  // Second pass: the radius (s_lo[i].x holds squared distances) and the smallest cosine.
  float r2 = 0.0, cosine = 1.0;
  for (uint k = 0u; k < 2u && q != 0xFFFFFFFFu; ++k) {
    if (!realTriangle(q, k)) continue;
    uint base = q * kIndicesPerQuad + 3u * k;
    for (uint j = 0u; j < 3u; ++j) {
      vec3 d = vertices[fixed_indices[base + j]].position - centre;
      r2 = max(r2, dot(d, d));
    }
  }
  for (uint k = 0u; k < count; ++k) cosine = min(cosine, dot(normals[k], axis));
  s_lo[i].x = r2;
  s_min[i] = cosine;
  barrier();
  for (uint stride = kTileInvocations / 2u; stride > 0u; stride >>= 1u) {
    if (i < stride) {
      s_lo[i].x = max(s_lo[i].x, s_lo[i + stride].x);
      s_min[i] = min(s_min[i], s_min[i + stride]);
    }
    barrier();
  }
  if (i != 0u) return;
  GpuTile tile;
  float radius = sqrt(s_lo[0].x);
  tile.sphere = total == 0u ? vec4(0.0, 0.0, 0.0, -1.0) : vec4(centre, radius + 1e-5 * (radius + length(centre)));
  float cutoff = s_min[0] - 1e-4;
  bool cone = p.orientation != 0.0 && total > 0u && l2 > 0.0 && cutoff > 0.01;
  tile.cone = cone ? vec4(axis, cutoff) : vec4(0.0, 0.0, 0.0, kNoCone);
  tile.first_index = 0u;
  tile.index_count = 3u * total;
  tile.pad0 = 0u;
  tile.pad1 = 0u;
  tiles[t] = tile;
}
