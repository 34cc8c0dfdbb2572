#include "png.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace mcgim {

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
  auto image = readImage(path);
  if (!image) return image.error();
  RenderedImage im;
  static_cast<RgbaImage&>(im) = std::move(*image);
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
  RenderedImage out;
  static_cast<RgbaImage&>(out) = downsampleImage(static_cast<const RgbaImage&>(image), factor);
  out.device = image.device;
  return out;
}

}  // namespace mcgim
