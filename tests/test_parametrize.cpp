// §4.2 chart parametrization: analytic cases (plane, developable cylinder, hemisphere against the Lambert
// equal-area map), injectivity, stretch floors on the assets, determinism, the atlas OBJ.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>
#include <sstream>
#include <string>
#include <tuple>

#include "parallel.h"
#include "parametrize.h"

namespace mcgim {
namespace {

constexpr double kPi = std::numbers::pi;

// Test-local meshes, tiny and exact.
// The quad a, b, c, d (counter-clockwise) as two triangles, split along a–c or, with !ac, along b–d.
void addQuad(Mesh& m, uint32_t a, uint32_t b, uint32_t c, uint32_t d, bool ac) {
  if (ac) {
    m.faces.push_back({a, b, c});
    m.faces.push_back({a, c, d});
  } else {
    m.faces.push_back({a, b, d});
    m.faces.push_back({b, c, d});
  }
}

// An nx×ny grid of points p(i, j) = f(i/nx, j/ny), each quad split along alternating diagonals.
template <class F>
Mesh gridMesh(int nx, int ny, F f) {
  Mesh m;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) m.positions.push_back(f(double(i) / nx, double(j) / ny));
  auto id = [&](int i, int j) { return uint32_t(j * (nx + 1) + i); };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) addQuad(m, id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1), (i + j) % 2 == 0);
  return m;
}

// A unit hemisphere (z >= 0): the pole, then `rings` rings of `sectors` vertices at polar angles up to π/2.
Mesh hemisphere(int rings, int sectors) {
  Mesh m;
  m.positions.push_back({0, 0, 1});
  for (int r = 1; r <= rings; ++r) {
    double phi = 0.5 * kPi * r / rings;
    for (int s = 0; s < sectors; ++s) {
      double th = 2 * kPi * s / sectors;
      m.positions.push_back({std::sin(phi) * std::cos(th), std::sin(phi) * std::sin(th), std::cos(phi)});
    }
  }
  auto id = [&](int r, int s) { return uint32_t(1 + (r - 1) * sectors + s % sectors); };
  for (int s = 0; s < sectors; ++s) m.faces.push_back({0, id(1, s), id(1, s + 1)});
  for (int r = 1; r < rings; ++r)
    for (int s = 0; s < sectors; ++s)
      addQuad(m, id(r, s), id(r + 1, s), id(r + 1, s + 1), id(r, s + 1), (r + s) % 2 == 0);
  return m;
}

Charts singleChart(const Mesh& m) {
  Charts c;
  c.face_chart.assign(m.faces.size(), 0);
  c.charts.resize(1);
  for (uint32_t f = 0; f < m.faces.size(); ++f) c.charts[0].faces.push_back(f);
  return c;
}

double surfaceArea(const Mesh& m) {
  double a = 0;
  for (const Face& f : m.faces)
    a += 0.5 * length(cross(m.positions[f[1]] - m.positions[f[0]], m.positions[f[2]] - m.positions[f[0]]));
  return a;
}

void expectInjective(const Atlas& atlas, const Mesh& mesh) {
  AtlasMetrics am = measureAtlas(mesh, atlas);
  EXPECT_EQ(am.flipped, 0u);
  EXPECT_EQ(am.boundary_overlaps, 0u);
  EXPECT_EQ(atlas.flipped_triangles, 0u);
  EXPECT_EQ(atlas.boundary_overlaps, 0u);
}

TEST(Parametrize, MeasureStretchIsOneForASimilarity) {
  Mesh m = gridMesh(4, 3, [](double u, double v) { return Vec3{u, 0.5 * v + 0.2 * u, 0.3 * v}; });
  std::vector<Vec2> uv;
  // Project onto the plane's orthonormal frame, then rotate and scale (scale must not matter).
  Vec3 e1 = normalize(Vec3{1, 0.2, 0}), n = normalize(cross(Vec3{1, 0.2, 0}, Vec3{0, 0.5, 0.3}));
  Vec3 e2 = cross(n, e1);
  for (const Vec3& p : m.positions) {
    double x = dot(p, e1), y = dot(p, e2);
    uv.push_back({7 * (0.6 * x - 0.8 * y), 7 * (0.8 * x + 0.6 * y)});
  }
  StretchMetrics s = measureStretch(m.positions, uv, m.faces);
  EXPECT_NEAR(s.l2, 1, 1e-12);
  EXPECT_NEAR(s.linf, 1, 1e-12);
  EXPECT_NEAR(s.efficiency, 1, 1e-12);
  EXPECT_EQ(s.flipped, 0u);
  uv[m.faces[0][0]] = uv[m.faces[0][1]] + (uv[m.faces[0][1]] - uv[m.faces[0][2]]) * 3.0;
  EXPECT_GE(measureStretch(m.positions, uv, m.faces).flipped, 1u);
}

TEST(Parametrize, PlanarChartMapsIsometrically) {
  // A curved-outline planar patch in a tilted plane, irregular triangle shapes.
  Mesh m = gridMesh(12, 9, [](double u, double v) {
    double x = u + 0.15 * std::sin(3 * v), y = v + 0.1 * u * u;
    return Vec3{x, 0.6 * y, 0.8 * y};
  });
  Atlas a = parametrize(m, singleChart(m));
  ASSERT_EQ(a.charts.size(), 1u);
  EXPECT_NEAR(a.stretch_efficiency, 1, 1e-6);
  EXPECT_NEAR(a.charts[0].l2_stretch, 1, 1e-6);
  EXPECT_NEAR(a.charts[0].linf_stretch, 1, 1e-3);
  EXPECT_NEAR(a.charts[0].uv_area, surfaceArea(m), 1e-6 * surfaceArea(m));
  EXPECT_NEAR(a.charts[0].surface_area, surfaceArea(m), 1e-12 * surfaceArea(m));
  expectInjective(a, m);
}

// A chart of one triangle is flattened isometrically unless a corner is sharper than 20°: then it is the
// equilateral triangle of its area (a sharp lone triangle pinches when sampled at any scale).
TEST(Parametrize, ALoneSharpTriangleIsFlattenedEquilateralWithItsArea) {
  for (double corner_degrees : {10.0, 30.0}) {
    Mesh m;
    const double h = std::tan(corner_degrees * std::numbers::pi / 180) / 2;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0.5, h, 0.1}};
    m.faces = {{0, 1, 2}};
    const Atlas a = parametrize(m, singleChart(m));
    ASSERT_EQ(a.charts.size(), 1u);
    const ChartParam& c = a.charts[0];
    std::vector<double> sides;
    for (int k = 0; k < 3; ++k) {
      const Vec2 d = c.uv[c.faces[0][(k + 1) % 3]] - c.uv[c.faces[0][k]];
      sides.push_back(std::sqrt(dot(d, d)));
    }
    const double longest = *std::max_element(sides.begin(), sides.end());
    const double shortest = *std::min_element(sides.begin(), sides.end());
    if (corner_degrees < 20) {
      EXPECT_NEAR(shortest / longest, 1, 1e-9) << corner_degrees;
      EXPECT_GT(c.l2_stretch, 1.1);  // no longer isometric
    } else {
      EXPECT_NEAR(c.l2_stretch, 1, 1e-6) << corner_degrees;  // isometric
      EXPECT_LT(shortest / longest, 0.9);
    }
    EXPECT_NEAR(c.uv_area, c.surface_area, 1e-9 * c.surface_area);  // one chart: the uv area is the surface's
    expectInjective(a, m);
  }
}

TEST(Parametrize, DevelopableCylinderPatchReachesEfficiencyOne) {
  // Vertices on a cylinder at a grid of (angle, height): every grid quad is a planar rectangle, so the
  // polyhedral surface is exactly developable and the optimum is an isometry (efficiency 1).
  Mesh m = gridMesh(24, 8, [](double u, double v) {
    double th = 1.5 * kPi * u;
    return Vec3{std::cos(th), std::sin(th), 1.2 * v};
  });
  Atlas a = parametrize(m, singleChart(m));
  EXPECT_NEAR(a.stretch_efficiency, 1, 1e-6);
  expectInjective(a, m);
}

// Lambert azimuthal equal-area map of the unit hemisphere onto the disk of radius √2, evaluated on the same
// mesh: the optimum can only be better. Its continuous efficiency is 1 / ((2 ln 2 + 3/4) / 2) ≈ 0.936.
TEST(Parametrize, HemisphereBeatsEqualAreaMapAndStaysBelowOne) {
  Mesh m = hemisphere(12, 48);
  std::vector<Vec2> lambert;
  for (const Vec3& p : m.positions) {
    double phi = std::acos(std::clamp(p.z, -1.0, 1.0)), r = 2 * std::sin(phi / 2);
    double th = std::atan2(p.y, p.x);
    lambert.push_back({r * std::cos(th), r * std::sin(th)});
  }
  StretchMetrics lam = measureStretch(m.positions, lambert, m.faces);
  ASSERT_EQ(lam.flipped, 0u);
  EXPECT_NEAR(lam.efficiency, 1 / ((2 * std::log(2.0) + 0.75) / 2), 0.01);  // the mesh is a hemisphere
  Atlas a = parametrize(m, singleChart(m));
  EXPECT_GT(a.stretch_efficiency, lam.efficiency);
  // Gauss curvature: a hemisphere (and its polyhedral version, with angle defects) is not developable.
  EXPECT_LT(a.stretch_efficiency, 0.999);
  expectInjective(a, m);
  std::cout << "hemisphere: efficiency " << a.stretch_efficiency << " (Lambert on the mesh " << lam.efficiency << ")\n";
}

TEST(Parametrize, RelativeScalingFollowsSqrtStretch) {
  // Two charts: a flat square (L2 = 1) and a hemisphere (L2 > 1). Scaled by s_i ∝ sqrt(L_i), uv area_i is
  // proportional to A_i·L_i, and the atlas efficiency is (Σ A_i)² / (Σ A_i L_i)².
  Mesh plane = gridMesh(8, 8, [](double u, double v) { return Vec3{u + 3, v, 0}; });
  Mesh hemi = hemisphere(8, 32);
  Mesh m = plane;
  uint32_t base = uint32_t(m.positions.size());
  m.positions.insert(m.positions.end(), hemi.positions.begin(), hemi.positions.end());
  for (const Face& f : hemi.faces) m.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
  Charts c;
  c.charts.resize(2);
  for (uint32_t f = 0; f < m.faces.size(); ++f) {
    uint32_t k = f < plane.faces.size() ? 0 : 1;
    c.face_chart.push_back(k);
    c.charts[k].faces.push_back(f);
  }
  Atlas a = parametrize(m, c);
  const ChartParam &p0 = a.charts[0], &p1 = a.charts[1];
  EXPECT_NEAR(p0.l2_stretch, 1, 1e-6);
  EXPECT_GT(p1.l2_stretch, 1.001);
  EXPECT_NEAR((p1.uv_area / p0.uv_area) / ((p1.surface_area * p1.l2_stretch) / (p0.surface_area * p0.l2_stretch)), 1,
              1e-9);
  EXPECT_NEAR(p0.uv_area + p1.uv_area, p0.surface_area + p1.surface_area, 1e-9 * (p0.surface_area + p1.surface_area));
  double sa = p0.surface_area + p1.surface_area;
  double expect = sa * sa / std::pow(p0.surface_area * p0.l2_stretch + p1.surface_area * p1.l2_stretch, 2);
  EXPECT_NEAR(a.stretch_efficiency, expect, 1e-9);
  ParametrizeOptions no_scaling;
  no_scaling.relative_scaling = false;
  Atlas b = parametrize(m, c, no_scaling);
  EXPECT_LE(b.stretch_efficiency, a.stretch_efficiency + 1e-12);
}

TEST(Parametrize, CountBoundaryOverlapsFindsASelfIntersection) {
  // A flat annulus sector of 340°, then squeezed in uv to 400° so its two ends overlap.
  Mesh m = gridMesh(40, 3, [](double u, double v) {
    double th = 340.0 / 180 * kPi * u, r = 1.3 - 0.3 * v;
    return Vec3{r * std::cos(th), r * std::sin(th), 0};
  });
  std::vector<Vec2> uv;
  for (const Vec3& p : m.positions) uv.push_back({p.x, p.y});
  EXPECT_EQ(countBoundaryOverlaps(uv, m.faces), 0u);
  for (int j = 0; j <= 3; ++j)
    for (int i = 0; i <= 40; ++i) {
      double th = 400.0 / 180 * kPi * i / 40, r = 1.3 - 0.3 * j / 3.0;
      uv[j * 41 + i] = {r * std::cos(th), r * std::sin(th)};
    }
  EXPECT_EQ(measureStretch(m.positions, uv, m.faces).flipped, 0u);
  EXPECT_GT(countBoundaryOverlaps(uv, m.faces), 0u);
}

TEST(Parametrize, ConcaveChartStaysInjective) {
  // A flat 340° annulus sector: its stretch optimum is itself (isometric) and the start must not overlap.
  Mesh m = gridMesh(60, 4, [](double u, double v) {
    double th = 340.0 / 180 * kPi * u, r = 1.3 - 0.3 * v;
    return Vec3{r * std::cos(th), r * std::sin(th), 0.2 * std::sin(3 * th) * v};
  });
  Atlas a = parametrize(m, singleChart(m));
  expectInjective(a, m);
  EXPECT_GT(a.stretch_efficiency, 0.9);
}

TEST(Parametrize, ClosedChartIsReportedNotCrashed) {
  // A chart without boundary (not a disk) cannot be flattened: it is counted as repaired and its faces as
  // flipped, and nothing else breaks.
  Mesh hemi = hemisphere(4, 12);
  Mesh m = hemi;
  uint32_t base = uint32_t(m.positions.size());
  for (const Vec3& p : hemi.positions) m.positions.push_back({p.x, p.y, -p.z});
  for (const Face& f : hemi.faces) m.faces.push_back({f[0] + base, f[2] + base, f[1] + base});
  // Weld the equator so the two halves close into a sphere.
  for (Face& f : m.faces)
    for (uint32_t& v : f)
      if (v >= base && std::abs(m.positions[v].z) < 1e-12) v -= base;
  Atlas a = parametrize(m, singleChart(m));
  ASSERT_EQ(a.charts.size(), 1u);
  EXPECT_TRUE(a.charts[0].repaired);
  EXPECT_EQ(a.repairs, 1u);
  EXPECT_GT(a.flipped_triangles, 0u);
}

TEST(Parametrize, AnnulusChartIsFlattenedWithoutFlips) {
  // Two boundary loops (not a disk): the inner loop stays free; the map must still have no flipped triangle.
  Mesh m = gridMesh(48, 4, [](double u, double v) {
    double th = 2 * kPi * u, r = 1.3 - 0.3 * v;
    return Vec3{r * std::cos(th), r * std::sin(th), 0.1 * v};
  });
  // Close the seam: the last column is the first.
  for (Face& f : m.faces)
    for (uint32_t& v : f)
      if (v % 49 == 48) v -= 48;
  Atlas a = parametrize(m, singleChart(m));
  EXPECT_EQ(a.flipped_triangles, 0u);
  EXPECT_EQ(a.boundary_overlaps, 0u);
}

TEST(Parametrize, EmptyChartGivesEmptyParam) {
  Mesh m = gridMesh(2, 2, [](double u, double v) { return Vec3{u, v, 0}; });
  Charts c = singleChart(m);
  c.charts.emplace_back();
  Atlas a = parametrize(m, c);
  ASSERT_EQ(a.charts.size(), 2u);
  EXPECT_TRUE(a.charts[1].uv.empty());
  EXPECT_NEAR(a.charts[0].l2_stretch, 1, 1e-9);
}

// `count` hemispheres side by side, the k-th scaled by 1 + 0.3k (different stretch, so different scales).
Mesh hemispheres(int count) {
  Mesh hemi = hemisphere(10, 40);
  Mesh m = hemi;
  for (int k = 1; k < count; ++k) {
    uint32_t base = uint32_t(m.positions.size());
    for (const Vec3& p : hemi.positions) m.positions.push_back(p * (1 + 0.3 * k) + Vec3{3.0 * k, 0, 0});
    for (const Face& f : hemi.faces) m.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
  }
  return m;
}

// The same uv bit for bit, the same uv areas and the same stretch efficiency.
void expectSameAtlas(const Atlas& a, const Atlas& b) {
  ASSERT_EQ(a.charts.size(), b.charts.size());
  for (size_t i = 0; i < a.charts.size(); ++i) {
    ASSERT_EQ(a.charts[i].uv.size(), b.charts[i].uv.size());
    for (size_t v = 0; v < a.charts[i].uv.size(); ++v) {
      EXPECT_EQ(a.charts[i].uv[v].x, b.charts[i].uv[v].x);
      EXPECT_EQ(a.charts[i].uv[v].y, b.charts[i].uv[v].y);
    }
    EXPECT_EQ(a.charts[i].uv_area, b.charts[i].uv_area);
  }
  EXPECT_EQ(a.stretch_efficiency, b.stretch_efficiency);
}

TEST(Parametrize, ResultDoesNotDependOnThreads) {
  Mesh m = hemispheres(4);
  const uint32_t per = uint32_t(m.faces.size() / 4);
  Charts c;
  c.charts.resize(4);
  for (uint32_t f = 0; f < m.faces.size(); ++f) {
    c.face_chart.push_back(f / per);
    c.charts[f / per].faces.push_back(f);
  }
  const ParametrizeOptions o;
  auto on = [&](int threads) {
    ThreadLimit limit(threads);
    return parametrize(m, c, o);
  };
  expectSameAtlas(on(1), on(2));
}

// build's split rounds parametrize again with a ParamCache: charts with the same faces take their earlier
// maps, the others are flattened, and the atlas equals one made without the cache bit for bit.
TEST(Parametrize, CachedMapsGiveTheSameAtlasAndFlattenOnlyNewCharts) {
  Mesh m = hemispheres(3);
  const uint32_t per = uint32_t(m.faces.size() / 3);
  auto charts = [&](bool split_last) {
    Charts c;
    c.charts.resize(split_last ? 4 : 3);
    for (uint32_t f = 0; f < m.faces.size(); ++f) {
      uint32_t k = f / per;
      if (split_last && k == 2 && (f - 2 * per) >= per / 2) k = 3;  // the third hemisphere in two (ring order)
      c.face_chart.push_back(k);
      c.charts[k].faces.push_back(f);
    }
    return c;
  };
  ParamCache cache;
  const Charts whole = charts(false), split = charts(true);
  expectSameAtlas(parametrize(m, whole, {}, nullProgress(), &cache), parametrize(m, whole));
  EXPECT_EQ(cache.misses, 3u);
  EXPECT_EQ(cache.hits, 0u);
  expectSameAtlas(parametrize(m, split, {}, nullProgress(), &cache), parametrize(m, split));
  EXPECT_EQ(cache.hits, 2u);    // the first two hemispheres
  EXPECT_EQ(cache.misses, 5u);  // and the two halves of the third
  expectSameAtlas(parametrize(m, whole, {}, nullProgress(), &cache), parametrize(m, whole));
  EXPECT_EQ(cache.hits, 5u);
}

}  // namespace
}  // namespace mcgim

namespace mcgim {
namespace {

struct AssetRun {
  Mesh mesh;
  Charts charts;
  Atlas atlas;
};

AssetRun runAsset(const std::string& file, int chart_count) {
  AssetRun r;
  Result<Mesh> mesh = loadMesh(std::string(MCGIM_ASSETS_DIR) + "/" + file);
  EXPECT_TRUE(mesh.ok()) << (mesh.ok() ? "" : mesh.error().message);
  if (!mesh) return r;
  r.mesh = std::move(mesh.value());
  Topology topology = buildTopology(r.mesh);
  ChartifyOptions co;
  co.charts = chart_count;
  r.charts = chartify(r.mesh, topology, co);
  r.atlas = parametrize(r.mesh, r.charts);
  return r;
}

std::string describe(const AssetRun& r) {
  std::ostringstream s;
  s << r.mesh.source << ": efficiency " << r.atlas.stretch_efficiency << ", repairs " << r.atlas.repairs << "\n";
  for (size_t i = 0; i < r.atlas.charts.size(); ++i) {
    const ChartParam& cp = r.atlas.charts[i];
    s << "  chart " << i << ": faces " << cp.faces.size() << " compact " << r.charts.charts[i].compactness << " planar "
      << r.charts.charts[i].planarity << " L2 " << cp.l2_stretch << " (start " << cp.start_l2_stretch
      << (cp.started_from_lscm ? " lscm" : " tutte") << ") steps " << cp.iterations << (cp.capped ? " capped" : "")
      << (cp.fell_back ? " fell-back" : "") << "\n";
  }
  return s.str();
}

// The paper's Table 1: the horse with 25 charts has L2 stretch efficiency 99.2%.
TEST(ParametrizeAssets, HorseAt25ChartsReachesPaperEfficiency) {
  AssetRun r = runAsset("horse.ply", 25);
  EXPECT_GE(r.atlas.stretch_efficiency, 0.992) << describe(r);
  expectInjective(r.atlas, r.mesh);
  std::cout << "horse 25 charts: efficiency " << r.atlas.stretch_efficiency << ", repairs " << r.atlas.repairs << "\n";
}

class EveryAsset : public ::testing::TestWithParam<const char*> {};

TEST_P(EveryAsset, At25ChartsIsInjectiveAndAbove95Percent) {
  AssetRun r = runAsset(GetParam(), 25);
  EXPECT_GE(r.atlas.stretch_efficiency, 0.95) << describe(r);
  expectInjective(r.atlas, r.mesh);
  std::cout << GetParam() << " 25 charts: efficiency " << r.atlas.stretch_efficiency << ", repairs " << r.atlas.repairs
            << "\n";
}

// Injectivity does not depend on the chart count: fewer, larger charts have more boundary contact, more,
// smaller ones more corners.
class ChartCounts : public ::testing::TestWithParam<std::tuple<const char*, int>> {};

TEST_P(ChartCounts, MapIsInjective) {
  AssetRun r = runAsset(std::get<0>(GetParam()), std::get<1>(GetParam()));
  expectInjective(r.atlas, r.mesh);
  EXPECT_GT(r.atlas.stretch_efficiency, 0.5) << describe(r);
  std::cout << std::get<0>(GetParam()) << " " << std::get<1>(GetParam()) << " charts: efficiency "
            << r.atlas.stretch_efficiency << ", repairs " << r.atlas.repairs << "\n";
}

INSTANTIATE_TEST_SUITE_P(Assets, ChartCounts,
                         ::testing::Values(std::make_tuple("horse.ply", 10), std::make_tuple("cow.ply", 8),
                                           std::make_tuple("teapot.obj", 60), std::make_tuple("spot.obj", 5),
                                           std::make_tuple("rocker-arm.off", 12), std::make_tuple("fandisk.obj", 50),
                                           std::make_tuple("woody.obj", 40),
                                           std::make_tuple("stanford-bunny.obj", 60)));

INSTANTIATE_TEST_SUITE_P(Assets, EveryAsset,
                         ::testing::Values("cow.ply", "fandisk.obj", "rocker-arm.off", "spot.obj", "stanford-bunny.obj",
                                           "teapot.obj", "woody.obj"));

}  // namespace
}  // namespace mcgim
