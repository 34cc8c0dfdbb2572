#version 450
// Nearest-sampled picture of the grid (charts in their colours, undefined samples dark).
layout(set = 0, binding = 0) uniform sampler2D u_picture;
layout(location = 0) in vec2 v_uv;
layout(location = 0) out vec4 o_color;

void main() { o_color = vec4(texture(u_picture, v_uv).rgb, 1.0); }
