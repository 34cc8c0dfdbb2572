#version 450
// §3 expansion of an MCGIM whose positions are RGBA32F (expand.glsl).
#extension GL_GOOGLE_include_directive : require
#include "expand.glsl"
