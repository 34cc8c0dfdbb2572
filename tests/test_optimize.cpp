// §4.6 geometry image optimization on synthetic MCGIMs: noisy samples are refit to the analytic surface,
// the energy never increases, unified clusters stay bit-identical and mesh-boundary samples stay put.
#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <random>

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
      sum += std::sqrt(double((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                              (a[2] - b[2]) * (a[2] - b[2])));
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

}  // namespace
}  // namespace mcgim
