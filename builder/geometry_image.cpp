// The MCGIM grid (§3): undefined samples are NaN in X, Y, Z together with chart kUndefinedChart.
#include "geometry_image.h"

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

}  // namespace mcgim
