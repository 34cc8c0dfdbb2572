// §4.4 Geometry image sampling: interior rasterization, boundary rasterization and non-manifold dilation of
// each chart, so every discrete chart is a disk. The per-chart rasterizer (raster.h) is shared with packing
// (§4.3), so a chart's packed footprint is exactly its defined samples.
#pragma once

#include <vector>

#include "geometry_image.h"
#include "pack.h"
#include "raster.h"

namespace mcgim {

struct SampleOptions {};

struct SampledImage {
  GeometryImage image;
  std::vector<SampleKind> kind;  // per image sample
  std::vector<uint32_t> face;    // per image sample, as ChartRaster::face
  size_t interior = 0, boundary = 0, dilated = 0;
};

Result<SampledImage> sample(const Mesh& mesh, const Charts& charts, const Atlas& atlas, const Layout& layout,
                            const SampleOptions& options = {}, Progress& progress = nullProgress());

}  // namespace mcgim
