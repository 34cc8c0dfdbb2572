// RGBA8 pictures and their image files: the one picture type of renders, textures, normal maps and debug
// pictures, and the one place that encodes and decodes them (stb).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "common.h"

namespace mcgim {

// An RGBA8 picture, row 0 first (texel (x, y) at byte 4·(y·width + x)).
struct RgbaImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;
  size_t size() const { return size_t(width) * size_t(height); }
  // Positive sizes and exactly width·height·4 bytes.
  bool valid() const { return width > 0 && height > 0 && rgba.size() == size() * 4; }
};

// The PNG file's bytes; empty when `image` is not valid() or encoding fails.
std::string encodePng(const RgbaImage& image);

// `image` as a PNG file, written atomically (writeFileAtomically). Errors: ErrorCode::Internal "PATH: image to
// write has no pixels or a wrong size", ErrorCode::Io "PATH: cannot write PNG" or the write's own.
Status writePng(const RgbaImage& image, const std::string& path);

// The image in `bytes` (PNG, JPEG, BMP, TGA, ... as stb reads them), forced to RGBA, row 0 first.
// Errors: ErrorCode::BadInput "NAME: cannot decode image (why)".
Result<RgbaImage> decodeImage(std::string_view bytes, const std::string& name);

// decodeImage of the file at `path`. Errors: ErrorCode::Io "PATH: cannot read (why)", decodeImage's.
Result<RgbaImage> readImage(const std::string& path);

// `image` reduced by `factor` per axis (the sizes must divide): each pixel the box mean of its factor×factor
// block, every channel alike, rounded to nearest (stb_image_resize). factor ≤ 1: a copy.
RgbaImage downsampleImage(const RgbaImage& image, int factor);

}  // namespace mcgim
