// The implicit texture coordinates of an MCGIM (§5, Figure 10): a k× texture has ((W−1)k+1)×((H−1)k+1) texels,
// texel centres on the grid samples, so the texture of the sample at grid (x, y) is at texel (xk, yk).
#pragma once

#include <string>

#include "common.h"
#include "geometry_image.h"
#include "rgba_image.h"

namespace mcgim {

// The texture scale k of a texture for `image`: (width − 1) / (W − 1) when both axes agree, else BadInput
// "NAME: TWxTH is not a k× texture of the WxH MCGIM".
Result<int> textureScaleFor(const GeometryImage& image, const RgbaImage& texture, const std::string& name);

// uv = grid · scale + offset (per axis), the implicit texture coordinates of the layout above.
struct TextureMapping {
  float scale[2] = {1, 1}, offset[2] = {0, 0};
};
TextureMapping mcgimTextureMapping(int scale, int texture_width, int texture_height);

}  // namespace mcgim
