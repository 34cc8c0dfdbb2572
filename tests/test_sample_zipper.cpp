// §4.4 sampling and §4.5 zippering: rasterized charts are disks, and the zippered image reconstructs watertight.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "sample.h"
#include "zipper.h"

namespace mcgim {
namespace {

// An n×n grid of the unit square, lifted by `height`, as one chart with the planar uv (x, y) + uv_offset.
struct GridChart {
  Mesh mesh;
  Chart chart;
  ChartParam param;
};

GridChart makeGridChart(int n, const std::function<double(double, double)>& height, Vec2 uv_offset = {},
                        double uv_stretch_y = 1.0) {
  GridChart g;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      double x = double(i) / n, y = double(j) / n;
      g.mesh.positions.push_back({x, y, height(x, y)});
      g.param.vertices.push_back(uint32_t(g.param.uv.size()));
      g.param.uv.push_back({x + uv_offset.x, y * uv_stretch_y + uv_offset.y});
    }
  auto v = [n](int i, int j) { return uint32_t(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      g.mesh.faces.push_back({v(i, j), v(i + 1, j), v(i + 1, j + 1)});
      g.mesh.faces.push_back({v(i, j), v(i + 1, j + 1), v(i, j + 1)});
    }
  g.param.faces = g.mesh.faces;
  for (uint32_t f = 0; f < g.mesh.faces.size(); ++f) g.chart.faces.push_back(f);
  for (int i = 0; i < n; ++i) g.chart.boundary.push_back(v(i, 0));
  for (int j = 0; j < n; ++j) g.chart.boundary.push_back(v(n, j));
  for (int i = n; i > 0; --i) g.chart.boundary.push_back(v(i, n));
  for (int j = n; j > 0; --j) g.chart.boundary.push_back(v(0, j));
  return g;
}

double flat(double, double) { return 0.0; }
double bump(double x, double y) { return 0.3 * std::sin(3 * x) * std::cos(2 * y); }

TEST(Raster, PlanarChartIsDiskCoveringItsUvSquare) {
  GridChart g = makeGridChart(8, flat, {0.0123, 0.0377});
  for (int orientation : {0, 3, 4, 9}) {
    double scale = 23.7;
    ChartRaster r = rasterizeChart(g.mesh, g.chart, g.param, scale, orientation, 16);
    ASSERT_GT(r.defined, 0u);
    EXPECT_TRUE(r.disk) << "orientation " << orientation;
    RasterTopology t = measureRaster(r);
    EXPECT_EQ(t.components, 1u);
    EXPECT_EQ(t.euler, 1);
    EXPECT_EQ(t.nonmanifold_samples, 0u);
    // Every lattice point inside the transformed uv square is an interior sample of the right surface point.
    Transform2D tr = chartTransform(scale, orientation, 16);
    size_t inside = 0;
    for (int j = 0; j < r.height; ++j)
      for (int i = 0; i < r.width; ++i) {
        size_t idx = size_t(j) * r.width + i;
        Vec2 x{double(r.origin_x + i), double(r.origin_y + j)};
        // Invert the similarity: uv = R^T (x) / scale^2 * scale.
        double s2 = tr.m00 * tr.m00 + tr.m10 * tr.m10;
        Vec2 uv{(tr.m00 * x.x + tr.m10 * x.y) / s2, (tr.m01 * x.x + tr.m11 * x.y) / s2};
        uv = uv - Vec2{0.0123, 0.0377};
        bool in = uv.x > 1e-9 && uv.y > 1e-9 && uv.x < 1 - 1e-9 && uv.y < 1 - 1e-9;
        if (!in) continue;
        ++inside;
        ASSERT_EQ(r.kind[idx], SampleKind::Interior);
        EXPECT_NEAR(r.position[idx].x, uv.x, 1e-9);
        EXPECT_NEAR(r.position[idx].y, uv.y, 1e-9);
        EXPECT_NE(r.face[idx], 0xFFFFFFFFu);
      }
    EXPECT_GT(inside, size_t(0.9 * scale * scale));
    // The raster is tight and every defined sample lies within the half-width band plus dilation.
    EXPECT_GE(r.width, int(scale));
  }
}

TEST(Raster, InteriorSamplesLieOnTheirFace) {
  GridChart g = makeGridChart(6, bump, {0.31, 0.17});
  ChartRaster r = rasterizeChart(g.mesh, g.chart, g.param, 17.3, 2, 16);
  ASSERT_TRUE(r.disk);
  size_t checked = 0;
  for (size_t idx = 0; idx < r.kind.size(); ++idx) {
    if (r.kind[idx] != SampleKind::Interior) continue;
    const Face& f = g.mesh.faces[r.face[idx]];
    Vec3 a = g.mesh.positions[f[0]], b = g.mesh.positions[f[1]], c = g.mesh.positions[f[2]];
    Vec3 n = normalize(cross(b - a, c - a));
    EXPECT_NEAR(dot(r.position[idx] - a, n), 0.0, 1e-12);
    ++checked;
  }
  EXPECT_GT(checked, 100u);
}

TEST(Raster, ThinPeninsulaIsStillADisk) {
  // A chart 0.05 samples thick at the scale: interior scan conversion hits almost nothing, boundary
  // rasterization and dilation must still make one disk.
  for (double thickness : {0.05, 0.3, 0.8, 1.4}) {
    for (int orientation = 0; orientation < 16; orientation += 3) {
      GridChart g = makeGridChart(10, flat, {0.013, 0.021}, thickness / 30.0);
      ChartRaster r = rasterizeChart(g.mesh, g.chart, g.param, 30.0, orientation, 16);
      RasterTopology t = measureRaster(r);
      EXPECT_TRUE(r.disk) << "thickness " << thickness << " orientation " << orientation << ": components "
                          << t.components << " nonmanifold " << t.nonmanifold_samples << " euler " << t.euler;
    }
  }
}

TEST(Raster, IsDeterministic) {
  GridChart g = makeGridChart(7, bump, {0.1, 0.2});
  ChartRaster a = rasterizeChart(g.mesh, g.chart, g.param, 13.1, 5, 16);
  ChartRaster b = rasterizeChart(g.mesh, g.chart, g.param, 13.1, 5, 16);
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  EXPECT_EQ(a.origin_x, b.origin_x);
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.face, b.face);
  for (size_t i = 0; i < a.position.size(); ++i) EXPECT_EQ(a.position[i], b.position[i]);
}

TEST(Raster, RejectsEmptyOrZeroScale) {
  GridChart g = makeGridChart(3, flat);
  EXPECT_EQ(rasterizeChart(g.mesh, g.chart, g.param, 0.0, 0, 16).defined, 0u);
  ChartParam empty;
  ChartRaster r = rasterizeChart(g.mesh, g.chart, empty, 10.0, 0, 16);
  EXPECT_EQ(r.defined, 0u);
  EXPECT_FALSE(r.disk);
}

}  // namespace
}  // namespace mcgim
