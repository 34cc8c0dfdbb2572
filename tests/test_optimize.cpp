// §4.6 geometry image optimization on synthetic MCGIMs: noisy samples are refit to the analytic surface,
// the energy never increases, unified clusters stay bit-identical and mesh-boundary samples stay put.
#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <optional>
#include <random>

#include "build.h"
#include "bvh.h"
#include "metrics.h"
#include "optimize.h"
#include "procedural.h"
#include "reconstruct.h"
#include "synthetic.h"

namespace mcgim {
namespace {

double uniform01(std::mt19937_64& rng) { return double(rng() >> 11) * 0x1.0p-53; }

// A synthetic MCGIM "zippered" by its bitwise-equal seam samples: clusters of identical positions.
ZipperedImage clustered(GeometryImage image) {
  ZipperedImage z;
  z.cluster.assign(image.size(), kUndefinedChart);
  z.on_mesh_boundary.assign(image.size(), 0);
  std::map<Float3, uint32_t> first;
  for (size_t i = 0; i < image.size(); ++i) {
    if (!image.defined(i)) continue;
    auto [it, inserted] = first.emplace(image.position[i], uint32_t(i));
    z.cluster[i] = it->second;
    if (!inserted) ++z.unified_samples;
  }
  z.unique_positions = first.size();
  z.image = std::move(image);
  return z;
}

// Moves every cluster by the same random offset of up to `amount` per coordinate.
void addNoise(ZipperedImage& z, double amount, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::map<uint32_t, Float3> moved;
  for (size_t i = 0; i < z.image.size(); ++i) {
    if (!z.image.defined(i)) continue;
    auto it = moved.find(z.cluster[i]);
    if (it == moved.end()) {
      Float3 p = z.image.position[i];
      for (float& c : p) c += float(amount * (2 * uniform01(rng) - 1));
      it = moved.emplace(z.cluster[i], p).first;
    }
    z.image.position[i] = it->second;
  }
}

double meanEdge(const GeometryImage& image) {
  Reconstruction r = reconstruct(image);
  double sum = 0;
  size_t n = 0;
  for (const Face& f : r.triangles)
    for (int k = 0; k < 3; ++k) {
      const Float3 &a = image.position[f[size_t(k)]], &b = image.position[f[size_t((k + 1) % 3)]];
      sum += std::sqrt(
          double((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2])));
      ++n;
    }
  return sum / double(n);
}

DistanceReport compareImage(const Mesh& reference, const GeometryImage& image) {
  CompareOptions o;
  o.samples = 200000;
  return compareSurfaces(reference, {}, reconstructionMesh(image, false), {}, o);
}

bool clustersIdentical(const ZipperedImage& z) {
  for (size_t i = 0; i < z.image.size(); ++i)
    if (z.image.defined(i) && z.image.position[i] != z.image.position[z.cluster[i]]) return false;
  return true;
}

// Bitwise equality of the positions (NaN of undefined samples included).
bool samePositions(const GeometryImage& a, const GeometryImage& b) {
  return a.position.size() == b.position.size() &&
         std::memcmp(a.position.data(), b.position.data(), a.position.size() * sizeof(Float3)) == 0;
}

bool energyNeverIncreases(const OptimizeReport& r) {
  for (size_t i = 1; i < r.energy.size(); ++i)
    if (r.energy[i] > r.energy[i - 1]) return false;
  return true;
}

TEST(Optimize, DihedralAngleGradientMatchesFiniteDifferences) {
  // (a, b, c) faces +z; the second face bends down (a roof seen from +z, convex) or up by 45°.
  Vec3 a{0, 0, 0}, b{1, 0, 0}, c{0.5, 1, 0};
  double flat = dihedralAngle(a, b, c, {0.5, -1, 0});
  EXPECT_NEAR(flat, 0, 1e-15);
  double convex = dihedralAngle(a, b, c, {0.5, -1, -1});
  double concave = dihedralAngle(a, b, c, {0.5, -1, 1});
  EXPECT_NEAR(std::abs(convex), std::atan(1.0), 1e-12);
  EXPECT_NEAR(convex, -concave, 1e-12);
  EXPECT_GT(convex, 0);
  std::mt19937_64 rng(3);
  for (int t = 0; t < 200; ++t) {
    std::array<Vec3, 4> v;
    for (Vec3& p : v) p = {2 * uniform01(rng) - 1, 2 * uniform01(rng) - 1, 2 * uniform01(rng) - 1};
    std::array<Vec3, 4> g;
    dihedralAngle(v[0], v[1], v[2], v[3], &g);
    const double h = 1e-6;
    for (int k = 0; k < 4; ++k)
      for (int c3 = 0; c3 < 3; ++c3) {
        std::array<Vec3, 4> lo = v, hi = v;
        lo[size_t(k)][c3] -= h;
        hi[size_t(k)][c3] += h;
        double fd = (dihedralAngle(hi[0], hi[1], hi[2], hi[3]) - dihedralAngle(lo[0], lo[1], lo[2], lo[3])) / (2 * h);
        if (std::abs(fd) > 1e3) continue;  // near the ±π branch cut
        ASSERT_NEAR(g[size_t(k)][c3], fd, 1e-5 * (1 + std::abs(fd))) << "case " << t << " vertex " << k;
      }
  }
}

TEST(Optimize, NoisyTorusIsRefitToTheSurface) {
  Mesh reference = makeTorus(1, 0.4, 256, 96);
  ZipperedImage clean = clustered(syntheticTorus(24, 16, 3));
  ASSERT_GT(clean.unified_samples, 0u);
  MeshStats ref_stats = measureMesh(reference);
  Watertightness before_w = measureWatertightness(clean.image, ref_stats);
  ZipperedImage noisy = clean;
  addNoise(noisy, 0.15 * meanEdge(clean.image), 5);
  ASSERT_TRUE(clustersIdentical(noisy));
  OptimizeReport report;
  ZipperedImage fitted = optimize(reference, noisy, {}, &report);
  double psnr_clean = compareImage(reference, clean.image).geometry_psnr;
  double psnr_noisy = compareImage(reference, noisy.image).geometry_psnr;
  double psnr_fit = compareImage(reference, fitted.image).geometry_psnr;
  std::printf("torus: clean %.2f dB, noisy %.2f dB, optimized %.2f dB; energy", psnr_clean, psnr_noisy, psnr_fit);
  for (double e : report.energy) std::printf(" %.4g", e);
  std::printf("\n");
  EXPECT_GT(psnr_fit, psnr_noisy + 8);
  EXPECT_GT(psnr_fit, psnr_clean);  // the refit beats sampling the surface exactly
  EXPECT_TRUE(energyNeverIncreases(report));
  EXPECT_LT(report.energy.back(), 0.5 * report.energy.front());
  EXPECT_EQ(fitted.cluster, noisy.cluster);
  EXPECT_TRUE(clustersIdentical(fitted));
  Watertightness after_w = measureWatertightness(fitted.image, ref_stats);
  EXPECT_EQ(after_w.watertight, before_w.watertight);
  EXPECT_EQ(after_w.boundary_edges, before_w.boundary_edges);
  EXPECT_EQ(report.variables, clean.unique_positions);
  EXPECT_GE(report.points, 10 * countDefined(clean.image));
}

// An open surface: the height field's border samples are on the mesh boundary and must not move.
TEST(Optimize, MeshBoundarySamplesStayFixed) {
  const int n = 24;
  GeometryImage image = syntheticHeightField(n);
  // The reference: the same height field, finely triangulated.
  Mesh reference = makeGrid(192, 192);
  for (Vec3& p : reference.positions) {
    double u = -1 + 2 * p.x, v = -1 + 2 * p.y;
    p = {u, v, 0.25 * std::sin(2.0 * u) * std::cos(3.0 * v)};
  }
  ZipperedImage z = clustered(image);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x)
      if (x == 0 || y == 0 || x == n - 1 || y == n - 1) z.on_mesh_boundary[z.image.index(x, y)] = 1;
  ZipperedImage noisy = z;
  addNoise(noisy, 0.1 * meanEdge(z.image), 9);
  OptimizeReport report;
  ZipperedImage fitted = optimize(reference, noisy, {}, &report);
  size_t moved = 0;
  for (size_t i = 0; i < z.image.size(); ++i) {
    if (!z.image.defined(i)) continue;
    if (z.on_mesh_boundary[i]) {
      EXPECT_EQ(fitted.image.position[i], noisy.image.position[i]) << "boundary sample " << i << " moved";
    } else if (fitted.image.position[i] != noisy.image.position[i]) {
      ++moved;
    }
  }
  EXPECT_GT(moved, 0u);
  EXPECT_TRUE(energyNeverIncreases(report));
  EXPECT_GT(compareImage(reference, fitted.image).geometry_psnr, compareImage(reference, noisy.image).geometry_psnr);
}

TEST(Optimize, DeterministicForSeed) {
  Mesh reference = makeIcosphere(4);
  ZipperedImage z = clustered(syntheticSphere(10));
  addNoise(z, 0.1 * meanEdge(z.image), 2);
  OptimizeOptions o;
  o.outer_iterations = 2;
  ZipperedImage a = optimize(reference, z, o), b = optimize(reference, z, o);
  EXPECT_TRUE(samePositions(a.image, b.image));
}

TEST(Optimize, InconsistentImageComesBackUnchanged) {
  ZipperedImage z = clustered(syntheticSphere(6));
  z.image.chart.pop_back();
  OptimizeReport report;
  ZipperedImage out = optimize(makeIcosphere(2), z, {}, &report);
  EXPECT_TRUE(samePositions(out.image, z.image));
  EXPECT_TRUE(report.energy.empty());
}

// ---- Acceptance on real meshes: the pipeline to a zippered MCGIM, then §4.6. ----

Mesh loadAssetMesh(const std::string& name) {
  auto m = loadMesh(std::string(MCGIM_ASSETS_DIR) + "/" + name);
  EXPECT_TRUE(m) << (m ? "" : m.error().message);
  return m ? std::move(*m) : Mesh{};
}

// chartify → parametrize → pack → sample → zipper at the paper's settings (25 charts), as build() runs them.
std::optional<ZipperedImage> zipperedAsset(const Mesh& mesh, size_t budget) {
  Topology topology = buildTopology(mesh);
  Charts charts = chartify(mesh, topology, {});
  Atlas atlas = parametrize(mesh, charts);
  PackOptions po;
  po.budget = budget;
  auto layout = pack(mesh, charts, atlas, po);
  if (!layout) return std::nullopt;
  auto sampled = sample(mesh, charts, atlas, *layout);
  if (!sampled) return std::nullopt;
  auto z = zipper(mesh, topology, charts, *sampled);
  if (!z) return std::nullopt;
  return std::move(*z);
}

// Geometry and normal PSNR of an MCGIM: 1M samples per side; shading_normal_psnr reads the §3
// central-difference normals per sample against the reference's area-weighted vertex normals.
DistanceReport compareAsMcgim(const Mesh& reference, const GeometryImage& image) {
  std::vector<uint32_t> vertex_sample;
  Mesh approx = reconstructionMesh(image, false, &vertex_sample);
  CompareOptions o;
  o.samples = 1000000;
  return compareSurfaces(reference, vertexNormals(reference), approx, vertexSampleNormals(image, vertex_sample), o);
}

// Defined samples whose §3 normal turns against the reference's interpolated normal at their closest point.
size_t flippedSampleNormals(const Mesh& reference, const GeometryImage& image) {
  const Bvh bvh = buildBvh(reference.positions, reference.faces);
  const std::vector<Vec3> normals = vertexNormals(reference);
  size_t flipped = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      if (!image.defined(x, y)) continue;
      const Float3 n = sampleNormal(image, x, y);
      const Float3& p = image.position[image.index(x, y)];
      const ClosestPoint cp = closestPoint(bvh, {p[0], p[1], p[2]});
      const Vec3 r = interpolateNormal(normals, reference.faces[cp.face], cp.u, cp.v);
      flipped += dot(Vec3{n[0], n[1], n[2]}, r) < 0;
    }
  return flipped;
}

struct RefitFigures {
  DistanceReport before, after;
  OptimizeReport report;
  bool watertight_before = false, watertight_after = false;
  size_t flipped_before = 0, flipped_after = 0;
};

RefitFigures refitAsset(const std::string& name) {
  RefitFigures f;
  Mesh mesh = loadAssetMesh(name);
  std::optional<ZipperedImage> z = zipperedAsset(mesh, 65536);
  EXPECT_TRUE(z.has_value()) << name;
  if (!z) return f;
  MeshStats stats = measureMesh(mesh);
  ZipperedImage fitted = optimize(mesh, *z, {}, &f.report);
  f.before = compareAsMcgim(mesh, z->image);
  f.after = compareAsMcgim(mesh, fitted.image);
  f.watertight_before = measureWatertightness(z->image, stats).watertight;
  f.watertight_after = measureWatertightness(fitted.image, stats).watertight;
  f.flipped_before = flippedSampleNormals(mesh, z->image);
  f.flipped_after = flippedSampleNormals(mesh, fitted.image);
  EXPECT_EQ(fitted.cluster, z->cluster);
  EXPECT_TRUE(clustersIdentical(fitted));
  std::printf(
      "%s 64K: geometry %.2f -> %.2f dB, normal %.2f -> %.2f dB, flipped sample normals %zu -> %zu, %zu outer "
      "iterations\n",
      name.c_str(), f.before.geometry_psnr, f.after.geometry_psnr, f.before.shading_normal_psnr,
      f.after.shading_normal_psnr, f.flipped_before, f.flipped_after, f.report.energy.size() - 1);
  return f;
}

// A refit never raises its energy, keeps the image watertight and gains at least 3 dB of geometry.
void expectWatertightGain(const RefitFigures& f) {
  EXPECT_TRUE(energyNeverIncreases(f.report));
  EXPECT_TRUE(f.watertight_before);
  EXPECT_TRUE(f.watertight_after);
  EXPECT_GE(f.after.geometry_psnr, f.before.geometry_psnr + 3.0);
}

// The bounds sit a little under the measured figures; the paper's Table 1 horse is 84.6 dB / 30.8 dB.
TEST(Optimize, HorseRefitGainsThreeDecibelsAndStaysWatertight) {
  RefitFigures f = refitAsset("horse.ply");
  expectWatertightGain(f);
  EXPECT_GE(f.after.geometry_psnr, 86.5);
  // The fit gains distance by sliding samples along the surface, which tilts their central differences;
  // OptimizeOptions::alignment_weight holds the normals where they were.
  EXPECT_GE(f.after.shading_normal_psnr, f.before.shading_normal_psnr - 0.05);
  EXPECT_GE(f.after.shading_normal_psnr, 31.6);
  EXPECT_LT(f.flipped_after, f.flipped_before);  // flipped §3 sample normals
  EXPECT_LE(f.flipped_after, 1u);
}

TEST(Optimize, FandiskRefitGainsThreeDecibelsAndStaysWatertight) {
  RefitFigures f = refitAsset("fandisk.obj");
  expectWatertightGain(f);
  EXPECT_LE(f.flipped_after * 10, f.flipped_before);
}

// Unevenness of the grid-to-surface map across chart boundaries: the mean |log(|x_s − x_i| / |x_i − x_ii|)| over
// boundary samples s whose neighbour on one side of a grid line is outside s's chart, i and ii the next two
// samples of the chart on the other side; edges of zero length left out. 0 for an evenly spaced grid line.
double boundaryUnevenness(const GeometryImage& image) {
  auto at = [&](int x, int y) {
    const Float3& p = image.position[image.index(x, y)];
    return Vec3{p[0], p[1], p[2]};
  };
  auto inChart = [&](int x, int y, uint32_t chart) {
    return image.defined(x, y) && image.chart[image.index(x, y)] == chart;
  };
  double sum = 0;
  size_t count = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      if (!image.defined(x, y)) continue;
      const uint32_t c = image.chart[image.index(x, y)];
      for (auto [dx, dy] : {std::pair{1, 0}, std::pair{0, 1}, std::pair{-1, 0}, std::pair{0, -1}}) {
        if (inChart(x - dx, y - dy, c) || !inChart(x + dx, y + dy, c) || !inChart(x + 2 * dx, y + 2 * dy, c)) continue;
        const double a = length(at(x + dx, y + dy) - at(x, y));
        const double b = length(at(x + 2 * dx, y + 2 * dy) - at(x + dx, y + dy));
        if (a > 0 && b > 0) {
          sum += std::abs(std::log(a / b));
          ++count;
        }
      }
    }
  return count ? sum / double(count) : 0;
}

// §4.6's regularization across the zippered boundaries (OptimizeOptions::regularize_iterations) evens the
// spacing of the samples from the boundary inwards, keeps the zipper (clusters, watertightness) and costs the
// fit little; off by default.
TEST(Optimize, RegularizationEvensTheSpacingAcrossZipperedBoundaries) {
  Mesh mesh = loadAssetMesh("spot.obj");
  std::optional<ZipperedImage> z = zipperedAsset(mesh, 16384);
  ASSERT_TRUE(z.has_value());
  const MeshStats stats = measureMesh(mesh);
  OptimizeReport off_report, on_report;
  const ZipperedImage off = optimize(mesh, *z, {}, &off_report);
  OptimizeOptions o;
  o.regularize_iterations = 10;
  const ZipperedImage on = optimize(mesh, *z, o, &on_report);
  EXPECT_EQ(off_report.regularized, 0u);
  EXPECT_GT(on_report.regularized, 0u);
  EXPECT_LT(on_report.regularized, on_report.variables);  // only the band around the boundaries
  EXPECT_EQ(on.cluster, z->cluster);
  EXPECT_TRUE(clustersIdentical(on));
  EXPECT_TRUE(measureWatertightness(on.image, stats).watertight);
  EXPECT_TRUE(energyNeverIncreases(on_report));
  const double zippered = boundaryUnevenness(z->image), uneven_off = boundaryUnevenness(off.image),
               uneven_on = boundaryUnevenness(on.image);
  const DistanceReport d_off = compareAsMcgim(mesh, off.image), d_on = compareAsMcgim(mesh, on.image);
  std::printf(
      "spot 16K unevenness across boundaries: zippered %.3f, optimized %.3f, regularized and optimized %.3f "
      "(%zu of %zu variables moved); geometry %.2f -> %.2f dB, normal %.2f -> %.2f dB\n",
      zippered, uneven_off, uneven_on, on_report.regularized, on_report.variables, d_off.geometry_psnr,
      d_on.geometry_psnr, d_off.shading_normal_psnr, d_on.shading_normal_psnr);
  EXPECT_LT(uneven_on, 0.9 * uneven_off);
  EXPECT_GE(d_on.geometry_psnr, d_off.geometry_psnr - 0.5);
  EXPECT_GE(d_on.shading_normal_psnr, d_off.shading_normal_psnr - 0.5);
}

}  // namespace
}  // namespace mcgim
