#version 450
// Draws the expanded MCGIM (or any GpuVertex buffer). Undefined samples go outside the clip volume, so the
// (u, u, u) filler triangles of expand.comp produce no fragments.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(location = 0) in vec3 a_position;
layout(location = 1) in uint a_chart;
layout(location = 2) in vec3 a_normal;
layout(location = 3) in uint a_flags;

layout(push_constant) uniform Push { DrawParams p; };

layout(location = 0) out vec3 v_world;
layout(location = 1) out vec3 v_normal;
layout(location = 2) flat out uint v_chart;
layout(location = 3) out float v_seam;

void main() {
  v_world = a_position;
  v_normal = a_normal;
  v_chart = a_chart;
  v_seam = (a_flags & kVertexSeam) != 0u ? 1.0 : 0.0;
  gl_Position = a_chart == kGpuUndefinedChart ? vec4(2.0, 2.0, 0.5, 1.0) : p.view_proj * vec4(a_position, 1.0);
}
