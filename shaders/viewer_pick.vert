#version 450
// The viewer's chart-id pass and selection highlight: the positions of mesh.vert (same expression, so the
// highlight lands on the engine's depth with LESS_OR_EQUAL), undefined samples moved outside the clip volume.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "viewer_shared.h"

layout(location = 0) in vec3 a_position;
layout(location = 1) in uint a_chart;

layout(push_constant) uniform Push { ViewerParams p; };

layout(location = 0) flat out uint v_chart;

void main() {
  v_chart = a_chart;
  gl_Position = a_chart == kGpuUndefinedChart ? vec4(2.0, 2.0, 0.5, 1.0) : p.view_proj * vec4(a_position, 1.0);
}
