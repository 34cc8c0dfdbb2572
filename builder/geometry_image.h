// The MCGIM grid (§3): a W×H image of 3D points. Undefined samples hold NaN in X, Y and Z together and the
// chart id kUndefinedChart; nothing else means undefined. Sample (x, y) is at index y*width + x.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common.h"

namespace mcgim {

constexpr uint32_t kUndefinedChart = 0xFFFFFFFFu;
// The most levels of detail a chain (and a file) holds.
constexpr size_t kMaxLevels = 16;
using Float3 = std::array<float, 3>;

// Positions on a uniform grid of codes: coordinate k of a defined sample is origin[k] + float(code) * step in
// float arithmetic without fused multiply-add (dequantizeCoordinate in mcz.h), code in [0, 2^bits).
struct PositionQuantization {
  int bits = 0;     // code bits per coordinate, 1..24
  Float3 origin{};  // the position of code (0, 0, 0)
  float step = 0;   // distance between neighbouring codes, the same on every axis (> 0)
};

// Surface distance between an image's reconstruction (§3) and the mesh it was built from, in units of that
// mesh's bounding-box diagonal: the larger of the two one-sided RMS distances and of the two one-sided maxima,
// from `samples` area-uniform samples on each surface (a level of detail's error).
struct SourceError {
  double rms = 0, max = 0;
  size_t samples = 0;
};

struct GeometryImage {
  int width = 0, height = 0;
  std::vector<Float3> position;  // width*height
  std::vector<uint32_t> chart;   // width*height, kUndefinedChart where undefined
  uint32_t chart_count = 0;
  std::string source;                             // the mesh it was built from
  std::map<std::string, std::string> attributes;  // builder options and other header text
  // Set when every defined position lies on this grid of codes (an image read from a .mcz file).
  std::optional<PositionQuantization> quantization;
  std::optional<SourceError> error;  // set by the builder's level chain, kept by the MCGIM file

  size_t index(int x, int y) const { return size_t(y) * size_t(width) + size_t(x); }
  size_t size() const { return size_t(width) * size_t(height); }
  bool defined(size_t i) const { return chart[i] != kUndefinedChart; }
  bool defined(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height && defined(index(x, y)); }
};

// A width×height image with every sample undefined.
GeometryImage makeGeometryImage(int width, int height);
// Marks sample i undefined (NaN position, kUndefinedChart).
void undefineSample(GeometryImage& image, size_t i);
size_t countDefined(const GeometryImage& image);
// The bounding box of the defined samples' positions (empty when none is defined).
Box3 definedBounds(const GeometryImage& image);
// SourceError as header text, "RMS MAX SAMPLES" (RMS and MAX with 17 significant digits: exact), and back (nullopt
// unless 0 <= RMS <= MAX < inf and nothing else follows).
std::string formatSourceError(const SourceError& error);
std::optional<SourceError> parseSourceError(const std::string& text);

// The attribute naming how many of its source's mesh holes the builder closed (close_holes.h): the image's
// boundary loops are the source's less these.
constexpr const char* kClosedHolesAttribute = "closed_holes";
// That count: 0 when the attribute is absent or not a plain decimal count.
size_t closedHoles(const GeometryImage& image);

}  // namespace mcgim
