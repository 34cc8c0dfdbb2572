#version 450
// Texture modes (shared.h): kModeTexture = the texture as albedo under mesh.frag's headlight Blinn-Phong;
// kModeTextureUnlit = the filtered texel colour alone (the signal, for comparisons); kModeNormalMap = the
// filtered texel as the normal (n·0.5 + 0.5 stored) under the headlight, with mesh.frag's shaded albedo. Anisotropic or trilinear
// filtering (below);
// the MCGIM texture's mip levels are coverage-weighted per chart (builder/texture.h).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(location = 0) in vec3 v_world;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec2 v_uv;

layout(push_constant) uniform Push { DrawParams p; };
layout(set = 0, binding = 0) uniform sampler2D u_texture;

layout(location = 0) out vec4 o_color;

// Anisotropic filtering (p.max_anisotropy > 1): the pixel's footprint in texels is the ellipse J·(unit disc),
// J = (dFdx, dFdy) of the texel coordinates; N trilinear taps spread over its major axis at the LOD of
// major / N, N = ceil(major / minor) clamped to [1, p.max_anisotropy], so the blur follows the footprint on the
// surface whatever the parametrization's stretch. The taps stay within half the major axis of the pixel, inside
// the reach of one trilinear tap at the major axis's LOD, so they read no farther past a chart boundary.
vec3 filtered(vec2 uv) {
  vec2 size = vec2(textureSize(u_texture, 0));
  vec2 dx = dFdx(uv) * size, dy = dFdy(uv) * size;
  float a = dx.x * dx.x + dy.x * dy.x, b = dx.x * dx.y + dy.x * dy.y, c = dx.y * dx.y + dy.y * dy.y;
  float root = sqrt(max(0.25 * (a - c) * (a - c) + b * b, 0.0));
  float major2 = 0.5 * (a + c) + root, minor2 = max(0.5 * (a + c) - root, 0.0);
  float major = sqrt(major2), minor = sqrt(minor2);
  if (p.max_anisotropy <= 1u || !(major > 0.0)) return texture(u_texture, uv).rgb;
  vec2 axis = abs(a - c) + abs(b) > 0.0 ? (a >= c ? vec2(major2 - c, b) : vec2(b, major2 - a)) : vec2(1.0, 0.0);
  axis = normalize(axis) * major / size;
  float n = clamp(ceil(major / max(minor, 1e-6 * major)), 1.0, float(p.max_anisotropy));
  float lod = log2(major / n);
  vec3 sum = vec3(0.0);
  for (float i = 0.0; i < n; i += 1.0) sum += textureLod(u_texture, uv + axis * ((i + 0.5) / n - 0.5), lod).rgb;
  return sum / n;
}

void main() {
  vec3 albedo = filtered(v_uv);
  if (p.mode == kModeTextureUnlit) {
    o_color = vec4(albedo, 1.0);
    return;
  }
  vec3 view = normalize(p.eye.xyz - v_world);
  vec3 normal = v_normal;
  if (p.mode == kModeNormalMap) {
    normal = albedo * 2.0 - 1.0;
    albedo = vec3(0.78, 0.78, 0.80);
  }
  float len = length(normal);
  vec3 n = len > 0.0 ? normal / len : view;
  if (dot(n, view) < 0.0) n = -n;
  float diffuse = max(dot(n, view), 0.0);
  float specular = pow(diffuse, 48.0);
  vec3 c = albedo * (0.12 + 0.88 * diffuse) + vec3(0.25 * specular);
  o_color = vec4(clamp(c, 0.0, 1.0), 1.0);
}
