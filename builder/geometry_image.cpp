// The MCGIM grid (§3): undefined samples are NaN in X, Y, Z together with chart kUndefinedChart.
#include "geometry_image.h"

#include <cmath>
#include <cstdio>

namespace mcgim {

namespace {
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
}

GeometryImage makeGeometryImage(int width, int height) {
  assert(width >= 0 && height >= 0);
  GeometryImage image;
  image.width = width;
  image.height = height;
  image.position.assign(image.size(), Float3{kNaN, kNaN, kNaN});
  image.chart.assign(image.size(), kUndefinedChart);
  return image;
}

void undefineSample(GeometryImage& image, size_t i) {
  assert(i < image.size());
  image.position[i] = Float3{kNaN, kNaN, kNaN};
  image.chart[i] = kUndefinedChart;
}

size_t countDefined(const GeometryImage& image) {
  size_t n = 0;
  for (uint32_t c : image.chart) n += c != kUndefinedChart;
  return n;
}

Box3 definedBounds(const GeometryImage& image) {
  Box3 box;
  for (size_t i = 0; i < image.size(); ++i)
    if (image.defined(i)) box.add(Vec3{image.position[i][0], image.position[i][1], image.position[i][2]});
  return box;
}

std::string formatSourceError(const SourceError& e) {
  char text[96];
  std::snprintf(text, sizeof(text), "%.17g %.17g %zu", e.rms, e.max, e.samples);
  return text;
}

std::optional<SourceError> parseSourceError(const std::string& text) {
  SourceError e;
  unsigned long long samples = 0;
  int used = 0;
  if (std::sscanf(text.c_str(), "%lf %lf %llu%n", &e.rms, &e.max, &samples, &used) != 3 || size_t(used) != text.size())
    return std::nullopt;
  if (!(e.rms >= 0) || !(e.max >= e.rms) || !std::isfinite(e.max)) return std::nullopt;
  e.samples = size_t(samples);
  return e;
}

size_t closedHoles(const GeometryImage& image) {
  auto it = image.attributes.find(kClosedHolesAttribute);
  if (it == image.attributes.end() || it->second.empty() || it->second.size() > 18) return 0;
  size_t n = 0;
  for (char c : it->second) {
    if (c < '0' || c > '9') return 0;
    n = n * 10 + size_t(c - '0');
  }
  return n;
}

}  // namespace mcgim
