#version 450
// A depth pyramid level from a single-sampled source (depth_pyramid.glsl).
#extension GL_GOOGLE_include_directive : require
#include "depth_pyramid.glsl"
