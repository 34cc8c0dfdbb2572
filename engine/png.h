// Renders as RGBA8 images: the per-pixel comparison the pixel-diff tests and `compare` use, and the
// box reduction of supersampled renders.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "common.h"
#include "rgba_image.h"

namespace mcgim {

// A render: its pixels (width·height·4, row 0 at the top) and the device that drew it. PNG files:
// rgba_image.h (writePng, encodePng).
struct RenderedImage : RgbaImage {
  std::string device;
};

// readImage (rgba_image.h) as a RenderedImage of no device.
Result<RenderedImage> readPng(const std::string& path);

struct ImageDiff {
  bool same_size = false;
  size_t differing = 0;      // pixels whose largest channel difference exceeds the threshold
  double fraction = 1.0;     // differing / pixels
  int max_difference = 255;  // largest channel difference over all pixels
  RenderedImage diff;        // black where equal, |a − b| scaled ×4, red where above the threshold
};
ImageDiff diffImages(const RenderedImage& a, const RenderedImage& b, int threshold);

// PSNR (dB, 255 peak, RGB) of `a` against `b` over the pixels where either differs from `background` by more
// than 2 in some channel (the model's pixels of two renders); 0 when there are none or the sizes differ.
double coveredPsnr(const RenderedImage& a, const RenderedImage& b, const std::array<uint8_t, 3>& background);
// The renderer's clear colour (0.16, 0.17, 0.20) in 8 bits.
constexpr std::array<uint8_t, 3> kClearColor = {41, 43, 51};

// `image` reduced by `factor` per axis (the sizes must divide): each pixel the box mean of its factor×factor block,
// every channel alike, rounded to nearest (stb_image_resize). Supersampled renders (RenderTarget) end here.
RenderedImage downsampleImage(const RenderedImage& image, int factor);

}  // namespace mcgim
