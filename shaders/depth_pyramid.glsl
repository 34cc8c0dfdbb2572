// One level of the depth pyramid (PyramidParams): the farthest depth of the source texels each texel covers.
// Included by depth_pyramid.comp and, with MCGIM_PYRAMID_MS, depth_pyramid_ms.comp (level 0 of a multisampled
// attachment: the farthest of every sample).
#include "shared.h"

layout(local_size_x = MCGIM_PYRAMID_GROUP, local_size_y = MCGIM_PYRAMID_GROUP) in;
#ifdef MCGIM_PYRAMID_MS
layout(set = 0, binding = 0) uniform sampler2DMS u_source;  // a multisampled depth attachment: every sample
#else
layout(set = 0, binding = 0) uniform sampler2D u_source;
#endif
layout(set = 0, binding = 1, r32f) uniform writeonly image2D u_level;
layout(push_constant) uniform Push { PyramidParams p; };

void main() {
  uvec2 d = gl_GlobalInvocationID.xy;
  if (d.x >= p.dst_width || d.y >= p.dst_height) return;
  uint x1 = d.x + 1u == p.dst_width ? p.src_width : 2u * d.x + 2u;
  uint y1 = d.y + 1u == p.dst_height ? p.src_height : 2u * d.y + 2u;
  float farthest = 0.0;
  for (uint y = 2u * d.y; y < y1; ++y)
    for (uint x = 2u * d.x; x < x1; ++x)
#ifdef MCGIM_PYRAMID_MS
      for (int s = 0; s < int(p.samples); ++s) farthest = max(farthest, texelFetch(u_source, ivec2(x, y), s).r);
#else
      farthest = max(farthest, texelFetch(u_source, ivec2(x, y), 0).r);
#endif
  imageStore(u_level, ivec2(d), vec4(farthest));
}
