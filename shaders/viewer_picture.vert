#version 450
// The viewer's 2D geometry-image view: a quad (triangle strip of 4 vertices from gl_VertexIndex).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "viewer_shared.h"

layout(push_constant) uniform Push { PictureParams p; };
layout(location = 0) out vec2 v_uv;

void main() {
  vec2 corner = vec2(float(gl_VertexIndex & 1), float((gl_VertexIndex >> 1) & 1));
  v_uv = mix(p.uv.xy, p.uv.zw, corner);
  gl_Position = vec4(mix(p.rect.xy, p.rect.zw, corner), 0.0, 1.0);
}
