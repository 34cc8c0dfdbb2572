#version 450
// One level of the depth pyramid (PyramidParams): the farthest depth of the source texels each texel covers.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = MCGIM_PYRAMID_GROUP, local_size_y = MCGIM_PYRAMID_GROUP) in;
layout(set = 0, binding = 0) uniform sampler2D u_source;
layout(set = 0, binding = 1, r32f) uniform writeonly image2D u_level;
layout(push_constant) uniform Push { PyramidParams p; };

void main() {
  uvec2 d = gl_GlobalInvocationID.xy;
  if (d.x >= p.dst_width || d.y >= p.dst_height) return;
  uint x1 = d.x + 1u == p.dst_width ? p.src_width : 2u * d.x + 2u;
  uint y1 = d.y + 1u == p.dst_height ? p.src_height : 2u * d.y + 2u;
  float farthest = 0.0;
  for (uint y = 2u * d.y; y < y1; ++y)
    for (uint x = 2u * d.x; x < x1; ++x) farthest = max(farthest, texelFetch(u_source, ivec2(x, y), 0).r);
  imageStore(u_level, ivec2(d), vec4(farthest));
}
