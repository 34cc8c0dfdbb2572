#version 450
// Texture modes of an ordinary indexed mesh: its own per-vertex texture coordinates (binding 1), so a source
// mesh and its MCGIM are drawn through the same fragment shader (mesh_texture.frag).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(location = 0) in vec3 a_position;
layout(location = 2) in vec3 a_normal;
layout(location = 4) in vec2 a_uv;

layout(push_constant) uniform Push { DrawParams p; };

layout(location = 0) out vec3 v_world;
layout(location = 1) out vec3 v_normal;
layout(location = 2) out vec2 v_uv;

void main() {
  v_uv = a_uv;
  v_world = a_position;
  v_normal = a_normal;
  gl_Position = p.view_proj * vec4(a_position, 1.0);
}
