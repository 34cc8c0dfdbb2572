#version 450
// Render modes (shared.h kMode*): shaded = headlight Blinn-Phong; charts = a colour per chart id under the
// same light; normals = n*0.5+0.5 of the interpolated §3 normal; seams = shaded with unified samples (§4.5)
// highlighted; wire lines = a constant colour.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(location = 0) in vec3 v_world;
layout(location = 1) in vec3 v_normal;
layout(location = 2) flat in uint v_chart;
layout(location = 3) in float v_seam;

layout(push_constant) uniform Push { DrawParams p; };

layout(location = 0) out vec4 o_color;

vec3 hsv(float h, float s, float v) {
  vec3 k = clamp(abs(mod(h * 6.0 + vec3(0.0, 4.0, 2.0), 6.0) - 3.0) - 1.0, 0.0, 1.0);
  return v * mix(vec3(1.0), k, s);
}

// Golden-ratio hue steps: consecutive chart ids get well separated hues.
vec3 chartColor(uint chart) {
  return hsv(fract(float(chart % 4096u) * 0.6180339887), 0.6, 0.95);
}

void main() {
  if (p.mode == kModeWireLines) {
    o_color = vec4(p.color.rgb, 1.0);
    return;
  }
  vec3 view = normalize(p.eye.xyz - v_world);
  float len = length(v_normal);
  vec3 n = len > 0.0 ? v_normal / len : view;
  if (p.mode == kModeNormals) {
    o_color = vec4(n * 0.5 + 0.5, 1.0);
    return;
  }
  if (dot(n, view) < 0.0) n = -n;
  // Headlight: light and viewer coincide, so the half vector is the view vector.
  float diffuse = max(dot(n, view), 0.0);
  float specular = pow(diffuse, 48.0);
  vec3 albedo = p.mode == kModeCharts ? chartColor(v_chart) : vec3(0.78, 0.78, 0.80);
  vec3 c = albedo * (0.12 + 0.88 * diffuse) + vec3(0.25 * specular);
  if (p.mode == kModeSeams) c = mix(c * 0.8, p.color.rgb, smoothstep(0.5, 1.0, v_seam));
  o_color = vec4(clamp(c, 0.0, 1.0), 1.0);
}
