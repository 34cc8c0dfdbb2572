#version 450
// mesh.vert for instances of a scene: the vertex of instance gl_InstanceIndex (the draw's first_instance)
// moved into the world by its GpuInstance; normals rotate with it.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(location = 0) in vec3 a_position;
layout(location = 1) in uint a_chart;
layout(location = 2) in vec3 a_normal;
layout(location = 3) in uint a_flags;

layout(std430, set = 0, binding = 0) readonly buffer Instances { GpuInstance instances[]; };
layout(push_constant) uniform Push { DrawParams p; };

layout(location = 0) out vec3 v_world;
layout(location = 1) out vec3 v_normal;
layout(location = 2) flat out uint v_chart;
layout(location = 3) out float v_seam;

vec3 rotateByQuaternion(vec4 q, vec3 v) {
  vec3 t = 2.0 * cross(q.xyz, v);
  return v + q.w * t + cross(q.xyz, t);
}

void main() {
  GpuInstance instance = instances[gl_InstanceIndex];
  vec3 world = rotateByQuaternion(instance.rotation, a_position * instance.translation_scale.w) +
               instance.translation_scale.xyz;
  v_world = world;
  v_normal = rotateByQuaternion(instance.rotation, a_normal);
  v_chart = a_chart;
  v_seam = (a_flags & kVertexSeam) != 0u ? 1.0 : 0.0;
  gl_Position = a_chart == kGpuUndefinedChart ? vec4(2.0, 2.0, 0.5, 1.0) : p.view_proj * vec4(world, 1.0);
}
