// §4.4 per-chart rasterization: interior scan conversion, boundary rasterization and non-manifold dilation of
// one chart on its own grid, so every discrete chart is a disk. Shared by packing (§4.3), where a chart's
// footprint is exactly its defined samples, and by sampling (sample.h).
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "parametrize.h"

namespace mcgim {

// Maps a chart's uv to its raster's sample coordinates: sample (i, j) of the raster sits at the point
// (i, j) of the image plane after rotation by `orientation` and scaling by `scale`.
struct Transform2D {
  double m00 = 1, m01 = 0, m10 = 0, m11 = 1, tx = 0, ty = 0;
  Vec2 apply(Vec2 p) const { return {m00 * p.x + m01 * p.y + tx, m10 * p.x + m11 * p.y + ty}; }
};
Transform2D chartTransform(double scale, int orientation, int orientations);

enum class SampleKind : uint8_t { Undefined = 0, Interior = 1, Boundary = 2, Dilated = 3 };

// One chart rasterized on its own (local) grid; the placement puts sample (i, j) at image (x+i, y+j).
struct ChartRaster {
  int width = 0, height = 0;
  std::vector<SampleKind> kind;  // width*height
  std::vector<Vec3> position;    // surface point of each defined sample
  std::vector<uint32_t> face;    // interior: the mesh face sampled; otherwise Topology::kNone
  size_t defined = 0;
  // Raster sample (i, j) sits at the point (origin_x + i, origin_y + j) of chartTransform(...).apply(uv).
  // The raster is the tight bounding box of its defined samples (empty raster: width = height = 0).
  int origin_x = 0, origin_y = 0;
  size_t interior = 0, boundary = 0, dilated = 0;
  bool disk = false;  // measureRaster(*this).disk, computed once by rasterizeChart
};

// Deterministic for the same inputs; a pure function of (chart, uv, scale, orientation).
ChartRaster rasterizeChart(const Mesh& mesh, const Chart& chart, const ChartParam& param, double scale, int orientation,
                           int orientations);

// A chart's uv boundary: the directed edges of ChartParam::faces with no reverse edge, in ascending
// (from, to) order. It depends on the faces alone, so §4.3's walk, which rasterizes every chart at many
// scales and orientations, computes it once per chart.
using UvEdges = std::vector<std::pair<uint32_t, uint32_t>>;
UvEdges chartBoundaryEdges(const ChartParam& param);
// rasterizeChart given chartBoundaryEdges(param); the same raster.
ChartRaster rasterizeChart(const Mesh& mesh, const Chart& chart, const ChartParam& param, double scale, int orientation,
                           int orientations, const UvEdges& boundary_edges);

// Topology of a raster's §3 reconstruction, from its defined mask alone (the diagonal choice of a full quad
// changes neither vertex fans nor the boundary). A discrete chart is usable iff `disk`.
struct RasterTopology {
  size_t vertices = 0, edges = 0, triangles = 0;
  size_t nonmanifold_samples = 0;  // no triangle, or triangles in more than one fan
  size_t components = 0;
  long euler = 0;
  bool disk = false;  // connected, every sample manifold, χ = 1 (planar, so one boundary loop)
};
RasterTopology measureRaster(const ChartRaster& raster);

}  // namespace mcgim
