#version 450
// §3 expansion of an MCGIM whose positions are 16-bit codes on its quantization grid (expand.glsl).
#extension GL_GOOGLE_include_directive : require
#define MCGIM_POSITIONS_Q16
#include "expand.glsl"
