// Push constants of the viewer's shaders (shaders/viewer_*.{vert,frag}), written once for C++ and GLSL;
// C++ checks the layout with static_assert (no hand-synced layouts).
#ifndef MCGIM_VIEWER_SHARED_H
#define MCGIM_VIEWER_SHARED_H

#ifdef __cplusplus
#include <cstddef>

#include "shared.h"
namespace mcgim::gpu {
#endif

// viewer_pick.vert + viewer_pick.frag write the chart id of each fragment (kGpuUndefinedChart where no
// surface); viewer_pick.vert + viewer_highlight.frag blend `color` over the fragments of chart `selected`.
struct ViewerParams {
  mat4 view_proj;
  vec4 color;     // rgb, alpha of the highlight
  uint selected;  // chart id to highlight
  uint pad0;
  uint pad1;
  uint pad2;
};

// viewer_picture.vert + viewer_picture.frag: the 2D geometry-image view, a textured quad drawn from an ImGui
// draw callback. rect = (x0, y0, x1, y1) in clip space, uv = (u0, v0, u1, v1) of its corners.
struct PictureParams {
  vec4 rect;
  vec4 uv;
};

#ifdef __cplusplus
static_assert(sizeof(PictureParams) == 32);
static_assert(sizeof(ViewerParams) == 96 && offsetof(ViewerParams, color) == 64 &&
              offsetof(ViewerParams, selected) == 80);
}  // namespace mcgim::gpu
#endif
#endif  // MCGIM_VIEWER_SHARED_H
