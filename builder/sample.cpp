// §4.4 Geometry image sampling (Sander et al. 2003): every chart rasterized by rasterizeChart at its packed
// place; each discrete chart must be a disk, and no 2×2 quad may hold samples of two charts.
#include "sample.h"

#include <string>

namespace mcgim {
namespace {

GeometryImage blankImage(int width, int height) {
  GeometryImage image;
  image.width = width;
  image.height = height;
  float nan = std::numeric_limits<float>::quiet_NaN();
  image.position.assign(image.size(), Float3{nan, nan, nan});
  image.chart.assign(image.size(), kUndefinedChart);
  return image;
}

}  // namespace

Result<SampledImage> sample(const Mesh& mesh, const Charts& charts, const Atlas& atlas, const Layout& layout,
                            const SampleOptions& /*options*/, Progress& progress) {
  size_t n = charts.charts.size();
  if (atlas.charts.size() != n || layout.placements.size() != n)
    return makeError(ErrorCode::BadUsage, "sample: charts, atlas and layout disagree on the chart count");
  if (layout.width <= 0 || layout.height <= 0 || size_t(layout.width) * size_t(layout.height) > (size_t(1) << 31))
    return makeError(ErrorCode::BadUsage, "sample: invalid image size " + std::to_string(layout.width) + "x" +
                                              std::to_string(layout.height));
  progress.stage("sample");
  SampledImage out;
  out.image = blankImage(layout.width, layout.height);
  out.image.chart_count = uint32_t(n);
  out.image.source = mesh.source;
  out.kind.assign(out.image.size(), SampleKind::Undefined);
  out.face.assign(out.image.size(), 0xFFFFFFFFu);
  for (size_t c = 0; c < n; ++c) {
    const ChartPlacement& place = layout.placements[c];
    double scale = place.scale > 0 ? place.scale : layout.scale;
    ChartRaster r =
        rasterizeChart(mesh, charts.charts[c], atlas.charts[c], scale, place.orientation, layout.orientations);
    if (r.defined == 0 || !r.disk) {
      RasterTopology t = measureRaster(r);
      return makeError(ErrorCode::Budget,
                       "sample: chart " + std::to_string(c) + " (" + std::to_string(charts.charts[c].faces.size()) +
                           " faces) is not a disk at " + std::to_string(r.defined) + " samples (components " +
                           std::to_string(t.components) + ", Euler " + std::to_string(t.euler) +
                           "); use a larger budget",
                       {uint32_t(c)});
    }
    for (int j = 0; j < r.height; ++j) {
      for (int i = 0; i < r.width; ++i) {
        size_t src = size_t(j) * size_t(r.width) + size_t(i);
        if (r.kind[src] == SampleKind::Undefined) continue;
        int x = place.x + i, y = place.y + j;
        if (x < 0 || y < 0 || x >= layout.width || y >= layout.height)
          return makeError(ErrorCode::Internal, "sample: chart " + std::to_string(c) + " lies outside the image");
        size_t dst = out.image.index(x, y);
        if (out.image.chart[dst] != kUndefinedChart)
          return makeError(ErrorCode::Internal, "sample: charts " + std::to_string(out.image.chart[dst]) + " and " +
                                                    std::to_string(c) + " overlap");
        Vec3 p = r.position[src];
        out.image.position[dst] = Float3{float(p.x), float(p.y), float(p.z)};
        out.image.chart[dst] = uint32_t(c);
        out.kind[dst] = r.kind[src];
        out.face[dst] = r.face[src];
      }
    }
    out.interior += r.interior;
    out.boundary += r.boundary;
    out.dilated += r.dilated;
    progress.update(double(c + 1) / double(n));
  }
  // The §3 rule must never join two charts: every quad's defined corners belong to one chart.
  const GeometryImage& im = out.image;
  for (int y = 0; y + 1 < im.height; ++y) {
    for (int x = 0; x + 1 < im.width; ++x) {
      uint32_t c = kUndefinedChart;
      for (size_t s : {im.index(x, y), im.index(x + 1, y), im.index(x + 1, y + 1), im.index(x, y + 1)}) {
        if (im.chart[s] == kUndefinedChart) continue;
        if (c != kUndefinedChart && im.chart[s] != c)
          return makeError(ErrorCode::Internal, "sample: charts " + std::to_string(c) + " and " +
                                                    std::to_string(im.chart[s]) + " share the quad at (" +
                                                    std::to_string(x) + ", " + std::to_string(y) + ")");
        c = im.chart[s];
      }
    }
  }
  return out;
}

}  // namespace mcgim
