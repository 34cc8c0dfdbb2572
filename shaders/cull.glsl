// Bindings and the visibility test of the cull passes, one batch (one level of one MCGIM, the instances
// drawn at it) a dispatch. Item k = instance-list entry k / tile_count × tile k % tile_count. A run is a
// maximal sequence of surviving items of one instance; its tiles' triangles are adjacent in the tiled index
// buffer, so a run is one draw. Deterministic: the test is recomputed identically, sums are integer scans.
#ifndef MCGIM_SHADERS_CULL_GLSL
#define MCGIM_SHADERS_CULL_GLSL
#include "shared.h"

layout(std430, set = 0, binding = 0) readonly buffer Tiles { GpuTile tiles[]; };
layout(std430, set = 0, binding = 1) readonly buffer Instances { GpuInstance instances[]; };
layout(std430, set = 0, binding = 2) readonly buffer Lists { uint lists[]; };
layout(std430, set = 0, binding = 3) buffer Flags { uint flags[]; };
layout(std430, set = 0, binding = 4) buffer Groups { uvec4 groups[]; };    // per workgroup: runs, tiles, triangles
layout(std430, set = 0, binding = 5) buffer Offsets { uvec4 offsets[]; };  // their exclusive prefix sums
layout(std430, set = 0, binding = 6) writeonly buffer Commands { DrawIndexedIndirect commands[]; };
layout(std430, set = 0, binding = 7) writeonly buffer Counts { CullCounts counts[]; };
layout(set = 0, binding = 8) uniform sampler2D u_pyramid;
layout(std140, set = 0, binding = 9) uniform Occlusion { OcclusionView occlusion; };
layout(push_constant) uniform Push { CullParams p; };

vec3 rotateByQuaternion(vec4 q, vec3 v) {
  precise vec3 t = 2.0 * cross(q.xyz, v);
  precise vec3 r = v + q.w * t + cross(q.xyz, t);
  return r;
}

// Plane k (0..5: x ≥ −w, x ≤ w, y ≥ −w, y ≤ w, z ≥ 0, z ≤ w) of the clip volume in world space, normalized.
vec4 frustumPlane(uint k) {
  mat4 m = transpose(p.view_proj);  // rows of view_proj
  precise vec4 plane;
  if (k == 0u) plane = m[3] + m[0];
  else if (k == 1u) plane = m[3] - m[0];
  else if (k == 2u) plane = m[3] + m[1];
  else if (k == 3u) plane = m[3] - m[1];
  else if (k == 4u) plane = m[2];
  else plane = m[3] - m[2];
  precise float len = sqrt((plane.x * plane.x + plane.y * plane.y) + plane.z * plane.z);
  precise vec4 unit = plane / len;
  return unit;
}

// Whether the sphere lies wholly behind the depth of the frame before: its box's nearest depth in that frame's
// view beyond the farthest depth of the pyramid texels over its projection. False where that is not known:
// no frame before, the box crossing that view's near plane or leaving its screen, more than 4 × 4 texels.
bool occluded(vec3 centre, float radius) {
  if (occlusion.valid == 0u) return false;
  vec2 lo = vec2(1.0), hi = vec2(-1.0);
  float nearest = 1.0;
  for (uint k = 0u; k < 8u; ++k) {
    vec3 corner = centre + radius * vec3((k & 1u) != 0u ? 1.0 : -1.0, (k & 2u) != 0u ? 1.0 : -1.0,
                                         (k & 4u) != 0u ? 1.0 : -1.0);
    vec4 clip = occlusion.view_proj * vec4(corner, 1.0);
    if (!(clip.w > 0.0) || !(clip.z >= 0.0)) return false;
    vec3 ndc = clip.xyz / clip.w;
    lo = min(lo, ndc.xy);
    hi = max(hi, ndc.xy);
    nearest = min(nearest, ndc.z);
  }
  if (lo.x < -1.0 || lo.y < -1.0 || hi.x > 1.0 || hi.y > 1.0) return false;
  vec2 size = occlusion.size.xy;
  ivec2 a = ivec2(clamp(floor((lo * 0.5 + 0.5) * size), vec2(0.0), size - 1.0));
  ivec2 b = ivec2(clamp(floor((hi * 0.5 + 0.5) * size), vec2(0.0), size - 1.0));
  int level = 0;
  while (level + 1 < int(occlusion.levels) &&
         ((b.x >> (level + 1)) - (a.x >> (level + 1)) > 1 || (b.y >> (level + 1)) - (a.y >> (level + 1)) > 1))
    ++level;
  // The last texel of a row or column covers the rest; level k is max(1, level 0 >> k) texels a side.
  ivec2 last = max(ivec2(occlusion.size.zw) >> level, ivec2(1)) - 1;
  ivec2 ta = min(a >> (level + 1), last), tb = min(b >> (level + 1), last);
  if (tb.x - ta.x > 3 || tb.y - ta.y > 3) return false;
  float farthest = 0.0;
  for (int y = ta.y; y <= tb.y; ++y)
    for (int x = ta.x; x <= tb.x; ++x) farthest = max(farthest, texelFetch(u_pyramid, ivec2(x, y), level).r);
  return nearest > farthest;
}

// Whether item k's tile may show: inside every frustum plane (kCullFrustum); for an instance whose list entry
// allows it (kCullCone), not facing away: for every point of the sphere and normal of the cone,
// dot(n, point − eye) > 0 fails; not behind the depth of the frame before (kCullOcclusion).
bool itemVisible(uint k) {
  uint entry = lists[p.list_offset + k / p.tile_count];
  GpuTile tile = tiles[k % p.tile_count];
  if (tile.index_count == 0u) return false;
  GpuInstance instance = instances[entry & ~kListConeAllowed];
  float scale = instance.translation_scale.w;
  precise vec3 centre = rotateByQuaternion(instance.rotation, tile.sphere.xyz * scale) + instance.translation_scale.xyz;
  precise float radius = tile.sphere.w * scale;
  if ((p.flags & kCullFrustum) != 0u) {
    for (uint i = 0u; i < 6u; ++i) {
      vec4 plane = frustumPlane(i);
      precise float distance = (plane.x * centre.x + plane.y * centre.y) + (plane.z * centre.z + plane.w);
      if (distance < -radius) return false;
    }
  }
  if ((p.flags & kCullCone) != 0u && (entry & kListConeAllowed) != 0u && tile.cone.w != kNoCone) {
    vec3 axis = rotateByQuaternion(instance.rotation, tile.cone.xyz);
    precise vec3 d = centre - p.eye.xyz;
    precise float along = (axis.x * d.x + axis.y * d.y) + axis.z * d.z;
    precise vec3 across = cross(axis, d);
    precise float sine = sqrt(max(0.0, 1.0 - tile.cone.w * tile.cone.w));
    precise float facing = along * tile.cone.w - length(across) * sine;
    if (facing > radius) return false;
  }
  if ((p.flags & kCullOcclusion) != 0u && occluded(centre, radius)) return false;
  return true;
}

bool runStart(uint k) {
  return k < p.item_count && flags[p.item_base + k] != 0u && (k % p.tile_count == 0u || flags[p.item_base + k - 1u] == 0u);
}
#endif
