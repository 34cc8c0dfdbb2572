#version 450
// Texture modes (shared.h): kModeTexture = the texture as albedo under mesh.frag's headlight Blinn-Phong;
// kModeTextureUnlit = the filtered texel colour alone (the signal, for comparisons). Trilinear filtering;
// the MCGIM texture's mip levels are coverage-weighted per chart (builder/texture.h).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(location = 0) in vec3 v_world;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec2 v_uv;

layout(push_constant) uniform Push { DrawParams p; };
layout(set = 0, binding = 0) uniform sampler2D u_texture;

layout(location = 0) out vec4 o_color;

void main() {
  vec3 albedo = texture(u_texture, v_uv).rgb;
  if (p.mode == kModeTextureUnlit) {
    o_color = vec4(albedo, 1.0);
    return;
  }
  vec3 view = normalize(p.eye.xyz - v_world);
  float len = length(v_normal);
  vec3 n = len > 0.0 ? v_normal / len : view;
  if (dot(n, view) < 0.0) n = -n;
  float diffuse = max(dot(n, view), 0.0);
  float specular = pow(diffuse, 48.0);
  vec3 c = albedo * (0.12 + 0.88 * diffuse) + vec3(0.25 * specular);
  o_color = vec4(clamp(c, 0.0, 1.0), 1.0);
}
