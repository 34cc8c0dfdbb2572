// A §4.3 layout's chart map: which chart's packed footprint covers each image sample.
#include "pack.h"
#include "pack_detail.h"
#include "parallel.h"

namespace mcgim {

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

}  // namespace mcgim
