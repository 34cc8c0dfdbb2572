#include "texture_mapping.h"

#include <cstdint>

namespace mcgim {

TextureMapping mcgimTextureMapping(int scale, int texture_width, int texture_height) {
  TextureMapping m;
  m.scale[0] = float(double(scale) / texture_width);
  m.scale[1] = float(double(scale) / texture_height);
  m.offset[0] = float(0.5 / texture_width);
  m.offset[1] = float(0.5 / texture_height);
  return m;
}

Result<int> textureScaleFor(const GeometryImage& image, const RgbaImage& texture, const std::string& name) {
  auto refuse = [&] {
    return makeError(ErrorCode::BadInput, name + ": " + std::to_string(texture.width) + "x" +
                                              std::to_string(texture.height) + " is not a k× texture of the " +
                                              std::to_string(image.width) + "x" + std::to_string(image.height) +
                                              " MCGIM (expected ((W-1)k+1)x((H-1)k+1))");
  };
  if (image.width < 2 || image.height < 2 || texture.width < 2 || texture.height < 2) return refuse();
  int k = (texture.width - 1) / (image.width - 1);
  if (k < 1 || int64_t(image.width - 1) * k + 1 != texture.width || int64_t(image.height - 1) * k + 1 != texture.height)
    return refuse();
  return k;
}

}  // namespace mcgim
