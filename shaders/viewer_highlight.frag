#version 450
// Blends the highlight colour over the selected chart; other charts produce no fragments.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "viewer_shared.h"

layout(location = 0) flat in uint v_chart;
layout(push_constant) uniform Push { ViewerParams p; };
layout(location = 0) out vec4 o_color;

void main() {
  if (v_chart != p.selected) discard;
  o_color = p.color;
}
