// A §4.3 layout's chart map: which chart's packed footprint covers each image sample, and its PNG.
#include <array>
#include <cstring>
#include <string>

#include "pack.h"
#include "pack_detail.h"
#include "parallel.h"
#include "rgba_image.h"

namespace mcgim {
namespace {

// Colour of chart c: hues spaced by the golden angle, so neighbouring ids differ.
std::array<uint8_t, 3> chartColour(uint32_t c) {
  const double hue = std::fmod(double(c) * 0.6180339887498949, 1.0) * 6.0;
  const double sat = 0.55 + 0.35 * double((c / 7) % 2), val = 0.95 - 0.25 * double((c / 3) % 2);
  const int i = int(hue);
  const double f = hue - i, p = val * (1 - sat), q = val * (1 - sat * f), t = val * (1 - sat * (1 - f));
  double r = 0, g = 0, b = 0;
  switch (i % 6) {
    case 0:
      r = val, g = t, b = p;
      break;
    case 1:
      r = q, g = val, b = p;
      break;
    case 2:
      r = p, g = val, b = t;
      break;
    case 3:
      r = p, g = q, b = val;
      break;
    case 4:
      r = t, g = p, b = val;
      break;
    default:
      r = val, g = p, b = q;
      break;
  }
  return {uint8_t(r * 255 + 0.5), uint8_t(g * 255 + 0.5), uint8_t(b * 255 + 0.5)};
}

}  // namespace

std::vector<uint32_t> layoutChartMap(const Layout& layout, const std::vector<Footprint>& placed) {
  std::vector<uint32_t> map(size_t(layout.width) * size_t(layout.height), kNoPackedChart);
  for (size_t c = 0; c < placed.size() && c < layout.placements.size(); ++c) {
    const Footprint& f = placed[c];
    const ChartPlacement& p = layout.placements[c];
    for (int y = 0; y < f.height; ++y)
      for (int x = 0; x < f.width; ++x) {
        if (!f.mask[size_t(y) * f.width + x]) continue;
        const int ix = p.x + f.x0 + x, iy = p.y + f.y0 + y;
        if (ix < 0 || iy < 0 || ix >= layout.width || iy >= layout.height) continue;
        map[size_t(iy) * layout.width + ix] = uint32_t(c);
      }
  }
  return map;
}

std::vector<Footprint> layoutFootprints(const Mesh& mesh, const Charts& charts, const Atlas& atlas,
                                        const Layout& layout) {
  std::vector<Footprint> f(std::min(layout.placements.size(), charts.charts.size()));
  parallelFor(f.size(), [&](size_t c) {
    const ChartPlacement& p = layout.placements[c];
    f[c] = detail::rasterFootprint(mesh, charts.charts[c], atlas.charts[c], chartBoundaryEdges(atlas.charts[c]),
                                   p.scale > 0 ? p.scale : layout.scale, p.orientation, layout.orientations);
  });
  return f;
}

Status writeChartMapPng(int width, int height, const std::vector<uint32_t>& chart_map, const std::string& path) {
  if (width < 1 || height < 1 || chart_map.size() != size_t(width) * size_t(height))
    return makeError(ErrorCode::BadUsage,
                     path + ": chart map does not match " + std::to_string(width) + "x" + std::to_string(height));
  RgbaImage picture;
  picture.width = width;
  picture.height = height;
  picture.rgba.assign(chart_map.size() * 4, 0);
  for (size_t i = 0; i < chart_map.size(); ++i) {
    if (chart_map[i] != kNoPackedChart) {
      auto c = chartColour(chart_map[i]);
      std::memcpy(&picture.rgba[i * 4], c.data(), 3);
    }
    picture.rgba[i * 4 + 3] = 255;
  }
  return writePng(picture, path);
}

Status writeLayoutPng(const Mesh& mesh, const Charts& charts, const Atlas& atlas, const Layout& layout,
                      const std::string& path) {
  return writeChartMapPng(layout.width, layout.height,
                          layoutChartMap(layout, layoutFootprints(mesh, charts, atlas, layout)), path);
}

}  // namespace mcgim
