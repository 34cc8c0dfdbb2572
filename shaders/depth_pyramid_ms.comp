#version 450
// Level 0 of a depth pyramid from a multisampled depth attachment (depth_pyramid.glsl).
#extension GL_GOOGLE_include_directive : require
#define MCGIM_PYRAMID_MS
#include "depth_pyramid.glsl"
