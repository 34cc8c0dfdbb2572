#include "png.h"

#include <stb_image.h>
#include <stb_image_resize.h>
#include <stb_image_write.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace mcgim {

Status writePng(const RenderedImage& image, const std::string& path) {
  if (image.width <= 0 || image.height <= 0 || image.rgba.size() != size_t(image.width) * size_t(image.height) * 4)
    return makeError(ErrorCode::Internal, path + ": image to write has no pixels or a wrong size");
  if (!stbi_write_png(path.c_str(), image.width, image.height, 4, image.rgba.data(), image.width * 4))
    return makeError(ErrorCode::Io, path + ": cannot write PNG");
  return okStatus();
}

std::string encodePng(const RenderedImage& image) {
  std::string bytes;
  if (image.width <= 0 || image.height <= 0 || image.rgba.size() != size_t(image.width) * size_t(image.height) * 4)
    return bytes;
  auto append = [](void* context, void* data, int size) {
    static_cast<std::string*>(context)->append(static_cast<const char*>(data), size_t(size));
  };
  if (!stbi_write_png_to_func(append, &bytes, image.width, image.height, 4, image.rgba.data(), image.width * 4))
    bytes.clear();
  return bytes;
}

double coveredPsnr(const RenderedImage& a, const RenderedImage& b, const std::array<uint8_t, 3>& background) {
  if (a.width != b.width || a.height != b.height || a.rgba.size() != b.rgba.size()) return 0;
  auto covered = [&](const RenderedImage& im, size_t i) {
    for (size_t c = 0; c < 3; ++c)
      if (std::abs(int(im.rgba[4 * i + c]) - int(background[c])) > 2) return true;
    return false;
  };
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < size_t(a.width) * size_t(a.height); ++i) {
    if (!covered(a, i) && !covered(b, i)) continue;
    for (size_t c = 0; c < 3; ++c) {
      const double d = double(a.rgba[4 * i + c]) - double(b.rgba[4 * i + c]);
      sum += d * d;
    }
    n += 3;
  }
  if (n == 0) return 0;
  return 10 * std::log10(255.0 * 255.0 / std::max(sum / double(n), 1e-12));
}

Result<RenderedImage> readPng(const std::string& path) {
  int w = 0, h = 0, channels = 0;
  unsigned char* data = stbi_load(path.c_str(), &w, &h, &channels, 4);
  if (!data) return makeError(ErrorCode::Io, path + ": cannot read PNG (" + std::string(stbi_failure_reason()) + ")");
  RenderedImage im;
  im.width = w;
  im.height = h;
  im.rgba.assign(data, data + size_t(w) * size_t(h) * 4);
  stbi_image_free(data);
  return im;
}

ImageDiff diffImages(const RenderedImage& a, const RenderedImage& b, int threshold) {
  ImageDiff d;
  d.same_size = a.width == b.width && a.height == b.height && a.rgba.size() == b.rgba.size() &&
                a.rgba.size() == size_t(a.width) * size_t(a.height) * 4;
  if (!d.same_size) return d;
  d.diff.width = a.width;
  d.diff.height = a.height;
  d.diff.rgba.assign(a.rgba.size(), 0);
  d.max_difference = 0;
  const size_t pixels = size_t(a.width) * size_t(a.height);
  for (size_t p = 0; p < pixels; ++p) {
    int worst = 0;
    for (int c = 0; c < 4; ++c) worst = std::max(worst, std::abs(int(a.rgba[4 * p + c]) - int(b.rgba[4 * p + c])));
    d.max_difference = std::max(d.max_difference, worst);
    uint8_t* out = &d.diff.rgba[4 * p];
    if (worst > threshold) {
      ++d.differing;
      out[0] = 255;
    } else {
      out[0] = out[1] = out[2] = uint8_t(std::min(255, worst * 4));
    }
    out[3] = 255;
  }
  d.fraction = pixels ? double(d.differing) / double(pixels) : 0.0;
  return d;
}

RenderedImage downsampleImage(const RenderedImage& image, int factor) {
  if (factor <= 1) return image;
  RenderedImage out;
  out.width = image.width / factor;
  out.height = image.height / factor;
  out.device = image.device;
  out.rgba.resize(size_t(out.width) * size_t(out.height) * 4);
  // The box filter is exact for integer ratios; no alpha channel, so colour is not weighted by alpha.
  stbir_resize_uint8_generic(image.rgba.data(), image.width, image.height, image.width * 4, out.rgba.data(),
                             out.width, out.height, out.width * 4, 4, STBIR_ALPHA_CHANNEL_NONE, 0, STBIR_EDGE_CLAMP,
                             STBIR_FILTER_BOX, STBIR_COLORSPACE_LINEAR, nullptr);
  return out;
}

}  // namespace mcgim
