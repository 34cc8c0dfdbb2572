// The MCGIM grid (§3): a W×H image of 3D points. Undefined samples hold NaN in X, Y and Z together and the
// chart id kUndefinedChart; nothing else means undefined. Sample (x, y) is at index y*width + x.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "common.h"

namespace mcgim {

constexpr uint32_t kUndefinedChart = 0xFFFFFFFFu;
using Float3 = std::array<float, 3>;

struct GeometryImage {
  int width = 0, height = 0;
  std::vector<Float3> position;  // width*height
  std::vector<uint32_t> chart;   // width*height, kUndefinedChart where undefined
  uint32_t chart_count = 0;
  std::string source;                              // the mesh it was built from
  std::map<std::string, std::string> attributes;   // builder options and other header text

  size_t index(int x, int y) const { return size_t(y) * size_t(width) + size_t(x); }
  size_t size() const { return size_t(width) * size_t(height); }
  bool defined(size_t i) const { return chart[i] != kUndefinedChart; }
  bool defined(int x, int y) const {
    return x >= 0 && y >= 0 && x < width && y < height && defined(index(x, y));
  }
};

// A width×height image with every sample undefined.
GeometryImage makeGeometryImage(int width, int height);
// Marks sample i undefined (NaN position, kUndefinedChart).
void undefineSample(GeometryImage& image, size_t i);
size_t countDefined(const GeometryImage& image);

}  // namespace mcgim
