#version 450
// Texture modes of an expanded MCGIM: implicit texture coordinates (builder/texture.h, Figure 10). Vertex i is
// sample i = grid point (i % grid_width, i / grid_width) (engine/expand.h), and uv = grid · scale + offset maps
// grid points to the texel centres of a k× texture. Undefined samples go outside the clip volume (mesh.vert).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(location = 0) in vec3 a_position;
layout(location = 1) in uint a_chart;
layout(location = 2) in vec3 a_normal;

layout(push_constant) uniform Push { DrawParams p; };

layout(location = 0) out vec3 v_world;
layout(location = 1) out vec3 v_normal;
layout(location = 2) out vec2 v_uv;

void main() {
  uint i = uint(gl_VertexIndex);
  vec2 grid = vec2(float(i % p.grid_width), float(i / p.grid_width));
  v_uv = grid * p.texture_map.xy + p.texture_map.zw;
  v_world = a_position;
  v_normal = a_normal;
  gl_Position = a_chart == kGpuUndefinedChart ? vec4(2.0, 2.0, 0.5, 1.0) : p.view_proj * vec4(a_position, 1.0);
}
