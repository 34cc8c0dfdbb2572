// MCGIM files, §3 reconstruction, synthetic MCGIMs, export.
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfVersion.h>
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>

#include "export.h"
#include "mcgim_file.h"
#include "procedural.h"
#include "reconstruct.h"
#include "synthetic.h"

namespace mcgim {
namespace {

namespace fs = std::filesystem;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Outputs of this suite live in their own folder of the shared test output directory.
std::string outputPath(const std::string& name) {
  const std::string dir = std::string(MCGIM_TEST_OUTPUT_DIR) + "/image";
  fs::create_directories(dir);
  return dir + "/" + name;
}

// A w×h grid, sample (x, y) at position f(x, y), chart 0, every sample defined.
template <class F>
GeometryImage grid(int w, int h, F f) {
  GeometryImage image = makeGeometryImage(w, h);
  image.chart_count = 1;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      image.position[image.index(x, y)] = f(x, y);
      image.chart[image.index(x, y)] = 0;
    }
  return image;
}

GeometryImage flatGrid(int w, int h) {
  return grid(w, h, [](int x, int y) { return Float3{float(x), float(y), 0.f}; });
}

Vec3 toVec(const Float3& p) { return {p[0], p[1], p[2]}; }

std::set<uint32_t> cornerSet(const Face& f) { return {f[0], f[1], f[2]}; }

// ---------------------------------------------------------------------------------------------------
// §3 quad rule

TEST(Reconstruct, QuadWithFewerThanThreeDefinedGivesNoTriangle) {
  for (int mask = 0; mask < 16; ++mask) {
    if (__builtin_popcount(unsigned(mask)) >= 3) continue;
    GeometryImage image = flatGrid(2, 2);
    const size_t corner[4] = {0, 1, 3, 2};  // a, b, c, d
    for (int k = 0; k < 4; ++k)
      if (!(mask >> k & 1)) undefineSample(image, corner[k]);
    std::array<Face, 2> out;
    EXPECT_EQ(quadTriangles(image, 0, 0, out), 0) << "mask " << mask;
    EXPECT_TRUE(reconstruct(image).triangles.empty());
  }
}

TEST(Reconstruct, EachThreeDefinedConfigurationGivesOneTriangleInCyclicOrder) {
  // a = 0, b = 1, c = 3, d = 2 in a 2×2 image. Missing corner -> the expected triangle.
  const size_t corner[4] = {0, 1, 3, 2};
  const Face expected[4] = {{1, 3, 2}, {0, 3, 2}, {0, 1, 2}, {0, 1, 3}};
  for (int missing = 0; missing < 4; ++missing) {
    GeometryImage image = flatGrid(2, 2);
    undefineSample(image, corner[missing]);
    std::array<Face, 2> out;
    ASSERT_EQ(quadTriangles(image, 0, 0, out), 1);
    EXPECT_EQ(out[0], expected[missing]) << "missing corner " << missing;
    // Counter-clockwise in the image plane (outward = +z for this flat chart).
    const Vec3 p = toVec(image.position[out[0][0]]), q = toVec(image.position[out[0][1]]),
               r = toVec(image.position[out[0][2]]);
    EXPECT_GT(cross(q - p, r - p).z, 0) << "missing corner " << missing;
  }
}

TEST(Reconstruct, FourDefinedSplitOnShorterDiagonal) {
  // Lift b: |a-c| is shorter.
  GeometryImage image = flatGrid(2, 2);
  image.position[1][2] = 0.5f;
  std::array<Face, 2> out;
  ASSERT_EQ(quadTriangles(image, 0, 0, out), 2);
  EXPECT_EQ(out[0], (Face{0, 1, 3}));
  EXPECT_EQ(out[1], (Face{0, 3, 2}));
  // Lift a instead: |b-d| is shorter.
  image = flatGrid(2, 2);
  image.position[0][2] = 0.5f;
  ASSERT_EQ(quadTriangles(image, 0, 0, out), 2);
  EXPECT_EQ(out[0], (Face{0, 1, 2}));
  EXPECT_EQ(out[1], (Face{1, 3, 2}));
  // Skewed in the plane: c pulled towards a.
  image = flatGrid(2, 2);
  image.position[3] = Float3{0.6f, 0.6f, 0.f};
  ASSERT_EQ(quadTriangles(image, 0, 0, out), 2);
  EXPECT_EQ(out[0], (Face{0, 1, 3}));
}

TEST(Reconstruct, DiagonalTieGoesToAC) {
  std::array<Face, 2> out;
  for (float scale : {1.f, 1e-3f, 0.37f}) {
    GeometryImage image = grid(2, 2, [&](int x, int y) { return Float3{x * scale, y * scale, 0.25f}; });
    ASSERT_EQ(quadTriangles(image, 0, 0, out), 2);
    EXPECT_EQ(out[0], (Face{0, 1, 3})) << scale;
    EXPECT_EQ(out[1], (Face{0, 3, 2})) << scale;
  }
}

TEST(Reconstruct, DiagonalTestUsesFloatArithmetic) {
  // |a-c|² = 2 + 2^-26 in exact arithmetic, 2 in float: a tie with |b-d|² = 2, so a–c wins in float where
  // double arithmetic would pick b–d.
  const float t = std::ldexp(1.f, -13);
  GeometryImage image = flatGrid(2, 2);
  image.position[3] = Float3{1.f, 1.f, t};  // c
  ASSERT_GT(2.0 + double(t) * double(t), 2.0);
  std::array<Face, 2> out;
  ASSERT_EQ(quadTriangles(image, 0, 0, out), 2);
  EXPECT_EQ(out[0], (Face{0, 1, 3}));
}

TEST(Reconstruct, DiagonalLengthIsSummedXYThenZ) {
  // dx² = 1, dy² = dz² = 2^-24: ((1 + 2^-24) + 2^-24) rounds to 1 in float, (1 + (2^-24 + 2^-24)) does not.
  // |b-d|² = 1 exactly, so the stated order gives a tie (a–c) and any other order gives b–d.
  const float e = std::ldexp(1.f, -12);
  GeometryImage image = flatGrid(2, 2);
  image.position[0] = Float3{0.f, 0.f, 0.f};  // a
  image.position[3] = Float3{1.f, e, e};      // c
  image.position[1] = Float3{0.f, 1.f, 0.f};  // b
  image.position[2] = Float3{0.f, 1.f, 1.f};  // d
  volatile float one = 1.f, tiny = e * e;
  ASSERT_NE(one + (tiny + tiny), one);  // the other order really differs
  std::array<Face, 2> out;
  ASSERT_EQ(quadTriangles(image, 0, 0, out), 2);
  EXPECT_EQ(out[0], (Face{0, 1, 3}));
  EXPECT_EQ(out[1], (Face{0, 3, 2}));
}

TEST(Reconstruct, TrianglesComeQuadByQuadInRowMajorOrder) {
  GeometryImage image = flatGrid(4, 3);
  undefineSample(image, image.index(2, 1));
  const Reconstruction r = reconstruct(image);
  std::vector<Face> expected;
  std::array<Face, 2> out;
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) {
      const int n = quadTriangles(image, x, y, out);
      for (int k = 0; k < n; ++k) expected.push_back(out[k]);
    }
  EXPECT_EQ(r.triangles, expected);
  // 6 quads, 4 of which touch the hole (3 defined): 2*2 + 4*1.
  EXPECT_EQ(r.triangles.size(), 8u);
}

TEST(Reconstruct, FlatGridWindingIsCounterClockwise) {
  GeometryImage image = grid(6, 5, [](int x, int y) { return Float3{float(x), float(y), 0.1f * float(x * y % 3)}; });
  undefineSample(image, image.index(2, 2));
  undefineSample(image, image.index(4, 0));
  for (const Face& f : reconstruct(image).triangles) {
    const Vec3 p = toVec(image.position[f[0]]), q = toVec(image.position[f[1]]), r = toVec(image.position[f[2]]);
    EXPECT_GT(cross(q - p, r - p).z, 0);
  }
}

// ---------------------------------------------------------------------------------------------------
// §3 normals

Vec3 expectedNormal(Vec3 right, Vec3 left, Vec3 up, Vec3 down) { return normalize(cross(right - left, up - down)); }

void expectNear(const Float3& n, Vec3 e, double tol = 1e-6) {
  EXPECT_NEAR(n[0], e.x, tol);
  EXPECT_NEAR(n[1], e.y, tol);
  EXPECT_NEAR(n[2], e.z, tol);
}

GeometryImage curvedGrid() {
  return grid(5, 5, [](int x, int y) { return Float3{float(x), float(y), 0.3f * float(x * x) - 0.2f * float(y * y)}; });
}

TEST(Normals, InteriorNormalIsCentralDifferenceCross) {
  const GeometryImage image = curvedGrid();
  auto P = [&](int x, int y) { return toVec(image.position[image.index(x, y)]); };
  expectNear(sampleNormal(image, 2, 2), expectedNormal(P(3, 2), P(1, 2), P(2, 3), P(2, 1)));
  const Float3 flat = sampleNormal(flatGrid(3, 3), 1, 1);
  expectNear(flat, {0, 0, 1}, 0);
}

TEST(Normals, UndefinedNeighbourIsReplacedBySampleItself) {
  GeometryImage image = curvedGrid();
  undefineSample(image, image.index(3, 2));
  undefineSample(image, image.index(2, 1));
  auto P = [&](int x, int y) { return toVec(image.position[image.index(x, y)]); };
  expectNear(sampleNormal(image, 2, 2), expectedNormal(P(2, 2), P(1, 2), P(2, 3), P(2, 2)));
  // The curved grid makes the replaced difference differ from the central one.
  const GeometryImage full = curvedGrid();
  const Float3 n_full = sampleNormal(full, 2, 2), n_cut = sampleNormal(image, 2, 2);
  EXPECT_GT(std::abs(n_full[0] - n_cut[0]) + std::abs(n_full[1] - n_cut[1]), 1e-3);
}

TEST(Normals, ImageBorderNeighbourIsReplacedBySampleItself) {
  const GeometryImage image = curvedGrid();
  auto P = [&](int x, int y) { return toVec(image.position[image.index(x, y)]); };
  expectNear(sampleNormal(image, 0, 0), expectedNormal(P(1, 0), P(0, 0), P(0, 1), P(0, 0)));
  expectNear(sampleNormal(image, 4, 4), expectedNormal(P(4, 4), P(3, 4), P(4, 4), P(4, 3)));
  expectNear(sampleNormal(image, 4, 2), expectedNormal(P(4, 2), P(3, 2), P(4, 3), P(4, 1)));
}

TEST(Normals, UndefinedOrDegenerateSampleHasZeroNormal) {
  GeometryImage image = curvedGrid();
  undefineSample(image, image.index(1, 1));
  expectNear(sampleNormal(image, 1, 1), {0, 0, 0}, 0);
  // Both horizontal neighbours undefined: the x difference vanishes.
  undefineSample(image, image.index(1, 3));
  undefineSample(image, image.index(3, 3));
  expectNear(sampleNormal(image, 2, 3), {0, 0, 0}, 0);
  // An isolated sample.
  GeometryImage single = makeGeometryImage(3, 3);
  single.chart_count = 1;
  single.position[4] = Float3{1, 2, 3};
  single.chart[4] = 0;
  expectNear(sampleNormal(single, 1, 1), {0, 0, 0}, 0);
}

TEST(Normals, ReconstructionNormalsMatchSampleNormal) {
  const GeometryImage image = syntheticHeightField(9);
  const Reconstruction r = reconstruct(image);
  ASSERT_EQ(r.normals.size(), image.size());
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) EXPECT_EQ(r.normals[image.index(x, y)], sampleNormal(image, x, y));
}

// ---------------------------------------------------------------------------------------------------
// Synthetic MCGIMs

double signedVolume(const GeometryImage& image, const std::vector<Face>& faces) {
  double v = 0;
  for (const Face& f : faces)
    v += dot(toVec(image.position[f[0]]), cross(toVec(image.position[f[1]]), toVec(image.position[f[2]]))) / 6.0;
  return v;
}

TEST(Synthetic, SphereHasStatedSizeAndTriangleCount) {
  for (int n : {2, 5, 16}) {
    const GeometryImage image = syntheticSphere(n);
    EXPECT_EQ(image.width, 3 * n + 2);
    EXPECT_EQ(image.height, 2 * n + 1);
    EXPECT_EQ(image.chart_count, 6u);
    EXPECT_EQ(countDefined(image), size_t(6 * n * n));
    EXPECT_EQ(reconstruct(image).triangles.size(), size_t(6 * 2 * (n - 1) * (n - 1))) << n;
    for (size_t i = 0; i < image.size(); ++i)
      if (image.defined(i)) {
        EXPECT_NEAR(length(toVec(image.position[i])), 1.0, 1e-6);
      }
  }
}

TEST(Synthetic, TorusHasStatedTriangleCount) {
  for (auto [nu, nv, charts] : {std::array{16, 16, 2}, std::array{5, 7, 3}, std::array{9, 4, 1}}) {
    const GeometryImage image = syntheticTorus(nu, nv, charts);
    EXPECT_EQ(image.chart_count, uint32_t(charts));
    EXPECT_EQ(reconstruct(image).triangles.size(), size_t(charts * 2 * (nu - 1) * (nv - 1)));
  }
}

TEST(Synthetic, HeightFieldTriangleCountFollowsTheRule) {
  for (int n : {5, 16, 23}) {
    const GeometryImage image = syntheticHeightField(n);
    size_t expected = 0, three = 0;
    auto hole = [](int x, int y) { return (x * 7 + y * 3) % 11 == 0; };
    for (int y = 0; y + 1 < n; ++y)
      for (int x = 0; x + 1 < n; ++x) {
        const int defined = !hole(x, y) + !hole(x + 1, y) + !hole(x, y + 1) + !hole(x + 1, y + 1);
        expected += defined == 4 ? 2 : defined == 3 ? 1 : 0;
        three += defined == 3;
      }
    EXPECT_GT(three, 0u);
    EXPECT_EQ(reconstruct(image).triangles.size(), expected) << n;
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) EXPECT_EQ(image.defined(x, y), !hole(x, y));
  }
}

TEST(Synthetic, SphereWindingIsConsistentlyOutward) {
  const GeometryImage image = syntheticSphere(16);
  const Reconstruction r = reconstruct(image);
  const double volume = signedVolume(image, r.triangles);
  EXPECT_GT(volume, 0.0);
  EXPECT_NEAR(volume, 4.0 / 3.0 * std::numbers::pi, 0.05 * 4.0);
  for (const Face& f : r.triangles) {
    const Vec3 p = toVec(image.position[f[0]]), q = toVec(image.position[f[1]]), s = toVec(image.position[f[2]]);
    EXPECT_GT(dot(cross(q - p, s - p), p + q + s), 0);
  }
  // Sample normals point outward too.
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      if (image.defined(x, y)) {
        EXPECT_GT(dot(toVec(r.normals[image.index(x, y)]), toVec(image.position[image.index(x, y)])), 0.9);
      }
}

TEST(Synthetic, TorusWindingIsConsistentlyOutward) {
  const GeometryImage image = syntheticTorus(32, 24, 3);
  const double volume = signedVolume(image, reconstruct(image).triangles);
  const double exact = 2 * std::numbers::pi * std::numbers::pi * 1.0 * 0.4 * 0.4;
  EXPECT_GT(volume, 0.0);
  EXPECT_NEAR(volume, exact, 0.03 * exact);
}

TEST(Synthetic, ChartsAreSeparatedByUndefinedSamples) {
  for (const GeometryImage& image : {syntheticSphere(6), syntheticTorus(6, 5, 3)}) {
    std::array<Face, 2> out;
    for (int y = 0; y + 1 < image.height; ++y)
      for (int x = 0; x + 1 < image.width; ++x) {
        const int n = quadTriangles(image, x, y, out);
        for (int k = 0; k < n; ++k) {
          EXPECT_EQ(image.chart[out[k][0]], image.chart[out[k][1]]);
          EXPECT_EQ(image.chart[out[k][0]], image.chart[out[k][2]]);
        }
      }
  }
}

// ---------------------------------------------------------------------------------------------------
// Statistics and meshes

TEST(ReconstructionStats, CountsSamplesVerticesAndDegenerateTriangles) {
  GeometryImage image = flatGrid(3, 3);
  undefineSample(image, image.index(2, 2));
  // Unify (1,0) with (0,0): the quads at x = 0 get a degenerate triangle each... only quad (0,0) uses both.
  image.position[image.index(1, 0)] = image.position[image.index(0, 0)];
  const ReconstructionStats s = measureReconstruction(image);
  EXPECT_EQ(s.samples, 9u);
  EXPECT_EQ(s.defined_samples, 8u);
  EXPECT_EQ(s.unique_vertices, 7u);
  EXPECT_EQ(s.triangles, reconstruct(image).triangles.size());
  size_t degenerate = 0;
  for (const Face& f : reconstruct(image).triangles)
    degenerate +=
        std::set<std::array<float, 3>>{image.position[f[0]], image.position[f[1]], image.position[f[2]]}.size() < 3;
  EXPECT_EQ(s.degenerate_triangles, degenerate);
  EXPECT_GT(degenerate, 0u);
  EXPECT_DOUBLE_EQ(s.packing_efficiency, 8.0 / 9.0);
}

TEST(ReconstructionMesh, UnweldedHasOneVertexPerDefinedSample) {
  const GeometryImage image = syntheticHeightField(12);
  std::vector<uint32_t> vertex_sample;
  const Mesh mesh = reconstructionMesh(image, false, &vertex_sample);
  EXPECT_EQ(mesh.positions.size(), countDefined(image));
  ASSERT_EQ(vertex_sample.size(), mesh.positions.size());
  const Reconstruction r = reconstruct(image);
  ASSERT_EQ(mesh.faces.size(), r.triangles.size());
  for (size_t f = 0; f < r.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(vertex_sample[mesh.faces[f][k]], r.triangles[f][k]);
  for (size_t v = 0; v < mesh.positions.size(); ++v)
    EXPECT_EQ(mesh.positions[v], toVec(image.position[vertex_sample[v]]));
}

TEST(ReconstructionMesh, WeldMergesIdenticalPositionsAndDropsDegenerateAndDuplicateFaces) {
  const GeometryImage sphere = syntheticSphere(5);
  std::vector<uint32_t> vertex_sample;
  const Mesh mesh = reconstructionMesh(sphere, true, &vertex_sample);
  // Cube-sphere vertices: 6n² samples, seams shared by two faces and corners by three.
  const int n = 5;
  EXPECT_EQ(mesh.positions.size(), size_t(6 * (n - 2) * (n - 2) + 12 * (n - 2) + 8));
  EXPECT_EQ(mesh.positions.size(), measureReconstruction(sphere).unique_vertices);
  EXPECT_EQ(mesh.faces.size(), size_t(6 * 2 * (n - 1) * (n - 1)));
  for (size_t v = 0; v < mesh.positions.size(); ++v)
    EXPECT_EQ(mesh.positions[v], toVec(sphere.position[vertex_sample[v]]));

  // Two unified neighbours give a degenerate triangle, a duplicated quad gives duplicate faces.
  GeometryImage image = flatGrid(3, 2);
  image.position[image.index(2, 0)] = image.position[image.index(1, 0)];
  image.position[image.index(2, 1)] = image.position[image.index(1, 1)];
  const Mesh welded = reconstructionMesh(image, true);
  EXPECT_EQ(welded.positions.size(), 4u);
  EXPECT_EQ(welded.faces.size(), 2u);  // quad (0,0) only; quad (1,0) collapses to segments
  for (const Face& f : welded.faces) EXPECT_EQ(cornerSet(f).size(), 3u);
}

// ---------------------------------------------------------------------------------------------------
// Watertightness (§3 definition: every edge two faces or one on a boundary, one fan per vertex)

TEST(Watertightness, SyntheticSphereWeldsIntoClosedGenusZeroSurface) {
  const MeshStats reference = measureMesh(makeIcosphere(2));
  ASSERT_EQ(reference.genus, 0);
  const Watertightness w = measureWatertightness(syntheticSphere(8), reference);
  EXPECT_TRUE(w.watertight) << w.reason;
  EXPECT_EQ(w.boundary_edges, 0u);
  EXPECT_EQ(w.stats.components, 1u);
  EXPECT_EQ(w.stats.faces, size_t(6 * 2 * 7 * 7));
}

TEST(Watertightness, SyntheticTorusWeldsIntoGenusOne) {
  const MeshStats reference = measureMesh(makeTorus(1.0, 0.4, 12, 8));
  ASSERT_EQ(reference.genus, 1);
  for (int charts : {1, 3}) {
    const Watertightness w = measureWatertightness(syntheticTorus(10, 7, charts), reference);
    EXPECT_TRUE(w.watertight) << charts << ": " << w.reason;
    EXPECT_EQ(w.stats.genus, 1);
  }
  // Against a sphere the topology differs.
  const Watertightness w = measureWatertightness(syntheticTorus(10, 7, 2), measureMesh(makeIcosphere(1)));
  EXPECT_FALSE(w.watertight);
  EXPECT_NE(w.reason.find("genus"), std::string::npos) << w.reason;
}

TEST(Watertightness, UnmatchedSeamSampleIsACrack) {
  GeometryImage image = syntheticSphere(6);
  // A seam sample of chart 0 (x = n-1) that no longer coincides with chart 1's copy.
  Float3& p = image.position[image.index(5, 2)];
  p[0] = std::nextafter(p[0], 2.f);
  const Watertightness w = measureWatertightness(image, measureMesh(makeIcosphere(1)));
  EXPECT_FALSE(w.watertight);
  EXPECT_GT(w.boundary_edges, 0u);
  EXPECT_NE(w.reason.find("boundary loops"), std::string::npos) << w.reason;
}

TEST(Watertightness, UnifiedColumnCollapsesToSegmentsAndStaysADisk) {
  const MeshStats disk = measureMesh(makeGrid(3, 3));
  ASSERT_EQ(disk.boundary_loops, 1u);
  GeometryImage image = flatGrid(5, 4);
  for (int y = 0; y < 4; ++y) image.position[image.index(2, y)] = image.position[image.index(1, y)];
  EXPECT_GT(measureReconstruction(image).degenerate_triangles, 0u);
  const Watertightness w = measureWatertightness(image, disk);
  EXPECT_TRUE(w.watertight) << w.reason;
}

TEST(Watertightness, ChartsTouchingAtOneSampleAreNonManifold) {
  GeometryImage image = makeGeometryImage(4, 4);
  image.chart_count = 2;
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) {
      const bool a = x < 2 && y < 2, b = x >= 2 && y >= 2;
      if (!a && !b) continue;
      image.position[image.index(x, y)] = Float3{float(x), float(y), 0.f};
      image.chart[image.index(x, y)] = a ? 0 : 1;
    }
  image.position[image.index(2, 2)] = image.position[image.index(1, 1)];
  MeshStats reference;
  reference.components = 1;
  reference.boundary_loops = 1;
  const Watertightness w = measureWatertightness(image, reference);
  EXPECT_FALSE(w.watertight);
  EXPECT_EQ(w.nonmanifold_vertices, 1u);
  EXPECT_NE(w.reason.find("non-manifold"), std::string::npos) << w.reason;
}

// ---------------------------------------------------------------------------------------------------
// MCGIM files

void expectSameImage(const GeometryImage& a, const GeometryImage& b) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  EXPECT_EQ(a.chart_count, b.chart_count);
  EXPECT_EQ(a.source, b.source);
  EXPECT_EQ(a.attributes, b.attributes);
  ASSERT_EQ(a.size(), b.position.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.chart[i], b.chart[i]) << i;
    for (int k = 0; k < 3; ++k) {
      if (std::isnan(a.position[i][k]))
        EXPECT_TRUE(std::isnan(b.position[i][k])) << i;
      else
        EXPECT_EQ(std::memcmp(&a.position[i][k], &b.position[i][k], sizeof(float)), 0) << i;
    }
  }
}

TEST(McgimFile, RoundTripIsExact) {
  GeometryImage image = syntheticTorus(13, 9, 3);
  image.source = "assets/horse.ply";
  image.attributes["options"] = "resolution=512 seed=7";
  image.attributes["note"] = "unicode \xc3\xa9 and spaces";
  image.position[5] = Float3{-0.f, 1e-40f, -3.4e38f};  // signed zero, denormal, huge
  image.chart[5] = 2;
  const std::string path = outputPath("round_trip.exr");
  ASSERT_TRUE(writeMcgim(image, path).ok());
  Result<GeometryImage> back = readMcgim(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  expectSameImage(image, *back);
  EXPECT_EQ(std::signbit(back->position[5][0]), true);
  // No temporary files are left next to the output.
  for (const auto& entry : fs::directory_iterator(fs::path(path).parent_path()))
    EXPECT_EQ(entry.path().filename().string().find("round_trip.exr.tmp"), std::string::npos);
}

TEST(McgimFile, WriteFailureLeavesNoPartialOutput) {
  const std::string dir = outputPath("atomic");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = dir + "/out.exr";
  ASSERT_TRUE(writeMcgim(syntheticSphere(3), path).ok());
  const auto size_before = fs::file_size(path);
  // An inconsistent image is refused and the earlier file survives untouched.
  GeometryImage bad = syntheticSphere(4);
  bad.position[bad.index(1, 1)][1] = kNaN;
  Status s = writeMcgim(bad, path);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::BadInput);
  EXPECT_NE(s.error().message.find(path), std::string::npos);
  EXPECT_EQ(fs::file_size(path), size_before);
  EXPECT_TRUE(readMcgim(path).ok());
  // A missing directory is an Io error.
  Status missing = writeMcgim(syntheticSphere(3), dir + "/no/such/dir/out.exr");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code, ErrorCode::Io);
  size_t entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) entries += (void(e), 1);
  EXPECT_EQ(entries, 1u);
}

TEST(McgimFile, ExtensionCheckIsCaseInsensitive) {
  EXPECT_TRUE(isMcgimPath("a/b/horse.exr"));
  EXPECT_TRUE(isMcgimPath("HORSE.EXR"));
  EXPECT_FALSE(isMcgimPath("horse.ply"));
  EXPECT_FALSE(isMcgimPath("exr"));
  EXPECT_FALSE(isMcgimPath("horse.exrx"));
}

// Raw OpenEXR writer for malformed files: channel name -> pixel type, values from the given image.
void writeRawExr(const std::string& path, const GeometryImage& image,
                 const std::vector<std::pair<std::string, Imf::PixelType>>& channels, int chart_count = -1,
                 bool with_version = true, Imf::Compression compression = Imf::ZIP_COMPRESSION) {
  Imf::Header header(image.width, image.height);
  header.compression() = compression;
  for (const auto& [name, type] : channels) header.channels().insert(name, Imf::Channel(type));
  if (with_version) header.insert("mcgim.version", Imf::IntAttribute(kMcgimFormatVersion));
  header.insert("mcgim.charts", Imf::IntAttribute(chart_count >= 0 ? chart_count : int(image.chart_count)));
  Imf::OutputFile file(path.c_str(), header);
  Imf::FrameBuffer fb;
  std::vector<std::vector<char>> storage;
  for (const auto& [name, type] : channels) {
    const size_t bytes = type == Imf::HALF ? 2 : 4;
    storage.emplace_back(image.size() * bytes);
    char* base = storage.back().data();
    for (size_t i = 0; i < image.size(); ++i) {
      const int k = name == "X" ? 0 : name == "Y" ? 1 : name == "Z" ? 2 : -1;
      if (type == Imf::UINT) {
        const uint32_t v = k < 0 ? image.chart[i] : uint32_t(i);
        std::memcpy(base + i * 4, &v, 4);
      } else if (type == Imf::FLOAT) {
        const float v = k >= 0 ? image.position[i][k] : 0.f;
        std::memcpy(base + i * 4, &v, 4);
      } else {
        const uint16_t v = 0x3c00;  // half 1.0
        std::memcpy(base + i * 2, &v, 2);
      }
    }
    fb.insert(name, Imf::Slice(type, base, bytes, bytes * size_t(image.width)));
  }
  file.setFrameBuffer(fb);
  file.writePixels(image.height);
}

const std::vector<std::pair<std::string, Imf::PixelType>> kGoodChannels = {
    {"X", Imf::FLOAT}, {"Y", Imf::FLOAT}, {"Z", Imf::FLOAT}, {"chart", Imf::UINT}};

std::vector<char> readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<char>(std::istreambuf_iterator<char>(in), {});
}
void writeBytes(const std::string& path, const std::vector<char>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

// The malformed files of tests/data/bad/bad_*.exr, regenerated into `dir`; returns name -> expected message part.
std::vector<std::pair<std::string, std::string>> writeBadFiles(const std::string& dir) {
  fs::create_directories(dir);
  std::vector<std::pair<std::string, std::string>> cases;
  const GeometryImage good = syntheticSphere(4);
  auto add = [&](const std::string& name, const std::string& why) {
    cases.push_back({dir + "/" + name, why});
    return dir + "/" + name;
  };
  writeRawExr(add("bad_channel_type.exr", "channel 'Y' must be FLOAT"), good,
              {{"X", Imf::FLOAT}, {"Y", Imf::HALF}, {"Z", Imf::FLOAT}, {"chart", Imf::UINT}});
  writeRawExr(add("bad_chart_type.exr", "channel 'chart' must be UINT"), good,
              {{"X", Imf::FLOAT}, {"Y", Imf::FLOAT}, {"Z", Imf::FLOAT}, {"chart", Imf::FLOAT}});
  writeRawExr(add("bad_missing_channel.exr", "missing channel 'Z'"), good,
              {{"X", Imf::FLOAT}, {"Y", Imf::FLOAT}, {"chart", Imf::UINT}});
  writeRawExr(add("bad_extra_channel.exr", "unexpected channel 'W'"), good,
              {{"X", Imf::FLOAT}, {"Y", Imf::FLOAT}, {"Z", Imf::FLOAT}, {"chart", Imf::UINT}, {"W", Imf::FLOAT}});
  {
    GeometryImage g = good;
    g.chart[g.index(1, 1)] = kUndefinedChart;
    writeRawExr(add("bad_defined_without_chart.exr", "defined position with undefined chart"), g, kGoodChannels);
  }
  {
    GeometryImage g = good;
    const size_t gutter = g.index(4, 0);
    g.chart[gutter] = 0;
    writeRawExr(add("bad_undefined_with_chart.exr", "undefined position with chart 0"), g, kGoodChannels);
  }
  writeRawExr(add("bad_chart_range.exr", "chart 5 >= chart count 5"), good, kGoodChannels, 5);
  {
    GeometryImage g = good;
    g.position[g.index(2, 2)][2] = kNaN;
    writeRawExr(add("bad_partial_nan.exr", "NaN in some but not all"), g, kGoodChannels);
  }
  {
    GeometryImage g = good;
    g.position[g.index(2, 2)][0] = std::numeric_limits<float>::infinity();
    writeRawExr(add("bad_infinite.exr", "infinite coordinate"), g, kGoodChannels);
  }
  writeRawExr(add("bad_no_version.exr", "missing int attribute mcgim.version"), good, kGoodChannels, -1, false);
  writeRawExr(add("bad_lossy_compression.exr", "lossy compression"), good, kGoodChannels, -1, true,
              Imf::PXR24_COMPRESSION);
  {
    const std::string full = dir + "/full.exr";
    GeometryImage big = syntheticTorus(40, 40, 2);
    EXPECT_TRUE(writeMcgim(big, full).ok());
    std::vector<char> bytes = readBytes(full);
    bytes.resize(bytes.size() * 2 / 3);
    writeBytes(add("bad_truncated.exr", "invalid OpenEXR data"), bytes);
    // dataWindow is box2i (xmin, ymin, xmax, ymax): make xmax absurd.
    bytes = readBytes(full);
    const std::string key("dataWindow\0box2i\0", 17);
    auto it = std::search(bytes.begin(), bytes.end(), key.begin(), key.end());
    EXPECT_NE(it, bytes.end());
    if (it != bytes.end()) {
      const size_t at = size_t(it - bytes.begin()) + key.size() + 4 + 8;
      const int32_t huge = 1 << 30;
      std::memcpy(bytes.data() + at, &huge, 4);
      writeBytes(add("bad_dimensions.exr", "absurd dimensions"), bytes);
      const size_t ymax_at = at + 4;
      std::memcpy(bytes.data() + ymax_at, &huge, 4);
      writeBytes(add("bad_dimensions_height.exr", "absurd dimensions"), bytes);
    }
    // The size field of mcgim.source claims 1.5 GB.
    bytes = readBytes(full);
    const std::string source_key("mcgim.source\0string\0", 20);
    it = std::search(bytes.begin(), bytes.end(), source_key.begin(), source_key.end());
    EXPECT_NE(it, bytes.end());
    if (it != bytes.end()) {
      const int32_t huge = 0x5a000013;
      std::memcpy(bytes.data() + (it - bytes.begin()) + source_key.size(), &huge, 4);
      writeBytes(add("bad_attribute_size.exr", "header attribute 'mcgim.source' has an impossible size"), bytes);
    }
    fs::remove(full);
  }
  {
    std::ofstream(add("bad_not_exr.exr", "not an OpenEXR file")) << "ply\nformat ascii 1.0\nend_header\n";
    std::ofstream(add("bad_empty.exr", "not an OpenEXR file"));
  }
  return cases;
}

TEST(McgimFile, MalformedFilesAreRejectedWithClearMessage) {
  for (const auto& [path, why] : writeBadFiles(outputPath("bad"))) {
    Result<GeometryImage> r = readMcgim(path);
    ASSERT_FALSE(r.ok()) << path;
    EXPECT_EQ(r.error().code, ErrorCode::BadInput) << path;
    EXPECT_EQ(r.error().message.rfind(path + ": ", 0), 0u) << r.error().message;
    EXPECT_NE(r.error().message.find(why), std::string::npos) << r.error().message;
    EXPECT_EQ(r.error().message.find('\n'), std::string::npos) << r.error().message;
  }
}

TEST(McgimFile, CommittedBadFilesAreRejected) {
  const fs::path dir = fs::path(MCGIM_TEST_DATA_DIR) / "bad";
  size_t count = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("bad_", 0) != 0 || entry.path().extension() != ".exr") continue;
    ++count;
    Result<GeometryImage> r = readMcgim(entry.path().string());
    ASSERT_FALSE(r.ok()) << name;
    EXPECT_EQ(r.error().code, ErrorCode::BadInput) << name << ": " << r.error().message;
  }
  EXPECT_GE(count, 10u);
}

TEST(McgimFile, LosslessCompressionsOtherThanZipAreRead) {
  const GeometryImage good = syntheticSphere(5);
  for (Imf::Compression c : {Imf::NO_COMPRESSION, Imf::RLE_COMPRESSION, Imf::ZIPS_COMPRESSION, Imf::PIZ_COMPRESSION}) {
    const std::string path = outputPath("lossless.exr");
    writeRawExr(path, good, kGoodChannels, -1, true, c);
    Result<GeometryImage> r = readMcgim(path);
    ASSERT_TRUE(r.ok()) << int(c) << ": " << r.error().message;
    GeometryImage expected = good;
    expected.source.clear();
    expectSameImage(expected, *r);
  }
}

// A missing input is bad input (exit code 2), like any other unusable input file.
TEST(McgimFile, MissingFileIsBadInput) {
  Result<GeometryImage> r = readMcgim(outputPath("does_not_exist.exr"));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::BadInput);
}

// Every single-byte corruption of a small file is rejected or read
// consistently, never a crash.
TEST(McgimFile, ByteCorruptionNeverCrashes) {
  const std::string path = outputPath("corrupt_src.exr"), bad = outputPath("corrupt.exr");
  ASSERT_TRUE(writeMcgim(syntheticSphere(3), path).ok());
  const std::vector<char> bytes = readBytes(path);
  for (size_t i = 0; i < bytes.size(); ++i) {
    std::vector<char> b = bytes;
    b[i] = char(b[i] ^ 0x5a);
    writeBytes(bad, b);
    Result<GeometryImage> r = readMcgim(bad);
    if (r.ok()) {
      EXPECT_EQ(r->position.size(), r->size());
    } else {
      EXPECT_EQ(r.error().code, ErrorCode::BadInput);
    }
  }
}

// A chain of three levels: tori of falling resolution, the same three charts, each with an error.
std::vector<GeometryImage> threeLevels() {
  std::vector<GeometryImage> levels;
  for (int k = 0; k < 3; ++k) {
    GeometryImage image = syntheticTorus(24 >> k, 16 >> k, 3);
    image.source = "assets/torus.obj";
    image.attributes["charts_id"] = "0123456789abcdef";
    image.error = SourceError{1e-4 * (k + 1), 1e-3 * (k + 1), 100000};
    levels.push_back(std::move(image));
  }
  return levels;
}

// The offsets of every int attribute `name` in a file's headers (its 4-byte value).
std::vector<size_t> intAttributeValues(const std::vector<char>& bytes, const std::string& name) {
  const std::string key = name + std::string("\0int\0", 5);
  std::vector<size_t> at;
  for (auto it = bytes.begin(); (it = std::search(it, bytes.end(), key.begin(), key.end())) != bytes.end(); ++it)
    at.push_back(size_t(it - bytes.begin()) + key.size() + 4);
  return at;
}

TEST(McgimFile, LevelsRoundTripAsOneMultiPartFileAndOneLevelStaysSinglePart) {
  const std::vector<GeometryImage> levels = threeLevels();
  const std::string path = outputPath("levels.exr");
  ASSERT_TRUE(writeMcgimLevels(levels, path).ok());
  auto back = readMcgimLevels(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  ASSERT_EQ(back->size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    expectSameImage(levels[k], (*back)[k]);
    ASSERT_TRUE((*back)[k].error.has_value());
    EXPECT_EQ((*back)[k].error->rms, levels[k].error->rms);
    EXPECT_EQ((*back)[k].error->max, levels[k].error->max);
    EXPECT_EQ((*back)[k].error->samples, levels[k].error->samples);
  }
  auto first = readMcgim(path);
  ASSERT_TRUE(first.ok()) << first.error().message;
  expectSameImage(levels[0], *first);
  // One level: a single-part file, read as a chain of one.
  const std::string single = outputPath("levels_one.exr");
  ASSERT_TRUE(writeMcgimLevels({levels[1]}, single).ok());
  int version = 0;
  std::vector<char> bytes = readBytes(single);
  std::memcpy(&version, bytes.data() + 4, 4);
  EXPECT_FALSE(Imf::isMultiPart(version));
  bytes = readBytes(path);
  std::memcpy(&version, bytes.data() + 4, 4);
  EXPECT_TRUE(Imf::isMultiPart(version));
  auto one = readMcgimLevels(single);
  ASSERT_TRUE(one.ok()) << one.error().message;
  ASSERT_EQ(one->size(), 1u);
  expectSameImage(levels[1], one->front());
}

// The header alone gives level 0's attributes, as the whole read does, for one level and for a chain; files
// that are no MCGIM are refused naming the file.
TEST(McgimFile, AttributesReadFromTheHeaderAloneAreThoseOfLevel0) {
  std::vector<GeometryImage> levels = threeLevels();
  for (GeometryImage& level : levels) level.attributes["source_hash"] = "fnv1a64:00000000deadbeef";
  const std::string chain = outputPath("attributes_chain.exr"), single = outputPath("attributes_one.exr");
  ASSERT_TRUE(writeMcgimLevels(levels, chain).ok());
  ASSERT_TRUE(writeMcgimLevels({levels[1]}, single).ok());
  for (const std::string& path : {chain, single}) {
    auto full = readMcgimLevels(path);
    ASSERT_TRUE(full.ok()) << full.error().message;
    auto header = readMcgimAttributes(path);
    ASSERT_TRUE(header.ok()) << header.error().message;
    EXPECT_EQ(*header, full->front().attributes) << path;
    EXPECT_EQ(header->at("source_hash"), "fnv1a64:00000000deadbeef") << path;
  }
  for (const std::string& path : {std::string(MCGIM_TEST_DATA_DIR) + "/bad/bad_channel_type.exr",
                                  outputPath("attributes_missing.exr"), std::string(MCGIM_ASSETS_DIR) + "/woody.obj"}) {
    auto refused = readMcgimAttributes(path);
    ASSERT_FALSE(refused.ok()) << path;
    EXPECT_EQ(refused.error().code, ErrorCode::BadInput) << path;
    EXPECT_NE(refused.error().message.find(path), std::string::npos) << refused.error().message;
  }
}

TEST(McgimFile, ChainWithAMissingMisnumberedOrTruncatedLevelIsRefused) {
  const std::string path = outputPath("levels_src.exr"), bad = outputPath("levels_bad.exr");
  ASSERT_TRUE(writeMcgimLevels(threeLevels(), path).ok());
  const std::vector<char> bytes = readBytes(path);
  const std::vector<size_t> count_at = intAttributeValues(bytes, "mcgim.levels");
  const std::vector<size_t> level_at = intAttributeValues(bytes, "mcgim.level");
  ASSERT_EQ(count_at.size(), 3u);
  ASSERT_EQ(level_at.size(), 3u);
  auto expectRefused = [&](const std::vector<char>& b, const std::string& part) {
    writeBytes(bad, b);
    auto r = readMcgimLevels(bad);
    ASSERT_FALSE(r.ok()) << part;
    EXPECT_EQ(r.error().code, ErrorCode::BadInput);
    EXPECT_NE(r.error().message.find(bad), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find(part), std::string::npos) << r.error().message;
    EXPECT_EQ(r.error().message.find('\n'), std::string::npos) << r.error().message;
    EXPECT_FALSE(readMcgim(bad).ok());
  };
  {  // every part says the chain has four levels: the last is missing
    std::vector<char> b = bytes;
    for (size_t at : count_at) b[at] = 4;
    expectRefused(b, "holds 3 of 4 levels: level 3 is missing");
  }
  {  // part 1 claims level 2: level 1 is missing
    std::vector<char> b = bytes;
    b[level_at[1]] = 2;
    expectRefused(b, "part 1 holds level 2: level 1 is missing");
  }
  {  // level 2 of other charts
    std::vector<char> b = bytes;
    const std::string id = "0123456789abcdef";
    auto it = std::find_end(b.begin(), b.end(), id.begin(), id.end());
    ASSERT_NE(it, b.end());
    *it = '9';
    expectRefused(b, "level 2: charts 9123456789abcdef differ from level 0's");
  }
  // Truncated anywhere in the samples: refused, never a crash.
  for (double keep : {0.5, 0.8, 0.95, 0.99}) {
    std::vector<char> b(bytes.begin(), bytes.begin() + std::ptrdiff_t(double(bytes.size()) * keep));
    writeBytes(bad, b);
    auto r = readMcgimLevels(bad);
    ASSERT_FALSE(r.ok()) << keep;
    EXPECT_EQ(r.error().code, ErrorCode::BadInput) << r.error().message;
  }
}

TEST(McgimFile, LevelsOfDifferentChartsAreNotWritten) {
  std::vector<GeometryImage> levels = threeLevels();
  levels[1].chart_count = 4;
  const std::string path = outputPath("levels_mismatch.exr");
  fs::remove(path);
  auto s = writeMcgimLevels(levels, path);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("level 1: 4 charts, level 0 has 3"), std::string::npos) << s.error().message;
  EXPECT_FALSE(fs::exists(path));
  levels = threeLevels();
  levels[2].attributes["charts_id"] = "fedcba9876543210";
  ASSERT_FALSE(writeMcgimLevels(levels, path).ok());
  EXPECT_FALSE(fs::exists(path));
}

// Every single-byte corruption of a two-level file is rejected or read consistently, never a crash.
TEST(McgimFile, ByteCorruptionOfAChainNeverCrashes) {
  std::vector<GeometryImage> levels = {syntheticSphere(3), syntheticSphere(2)};
  const std::string path = outputPath("corrupt_levels_src.exr"), bad = outputPath("corrupt_levels.exr");
  ASSERT_TRUE(writeMcgimLevels(levels, path).ok());
  const std::vector<char> bytes = readBytes(path);
  for (size_t i = 0; i < bytes.size(); ++i) {
    std::vector<char> b = bytes;
    b[i] = char(b[i] ^ 0x5a);
    writeBytes(bad, b);
    auto r = readMcgimLevels(bad);
    if (r.ok()) {
      for (const GeometryImage& level : *r) EXPECT_EQ(level.position.size(), level.size());
    } else {
      EXPECT_EQ(r.error().code, ErrorCode::BadInput);
    }
  }
}

// ---------------------------------------------------------------------------------------------------
// Export

// A sphere with one lone sample and one sample whose §3 normal is zero (both horizontal neighbours gone),
// so the exported normal fallback is exercised.
GeometryImage exportTestImage() {
  GeometryImage image = syntheticSphere(6);
  undefineSample(image, image.index(1, 3));
  undefineSample(image, image.index(3, 3));
  return image;
}

// Defined samples used by a triangle, in sample order (the exported vertices).
std::vector<uint32_t> usedSamples(const GeometryImage& image) {
  std::vector<char> used(image.size(), 0);
  for (const Face& f : reconstruct(image).triangles)
    for (uint32_t s : f) used[s] = 1;
  std::vector<uint32_t> out;
  for (uint32_t s = 0; s < image.size(); ++s)
    if (used[s]) out.push_back(s);
  return out;
}

TEST(Export, PlyIsBinaryWithPositionsNormalsAndChart) {
  const GeometryImage image = exportTestImage();
  const std::string path = outputPath("export.ply");
  ASSERT_TRUE(exportReconstruction(image, path).ok());
  const std::vector<char> bytes = readBytes(path);
  const std::string text(bytes.begin(), bytes.end());
  const size_t end = text.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  const std::string header = text.substr(0, end);
  EXPECT_NE(header.find("format binary_little_endian 1.0"), std::string::npos);
  EXPECT_NE(header.find("property uint chart"), std::string::npos);
  const std::vector<uint32_t> samples = usedSamples(image);
  const Reconstruction r = reconstruct(image);
  EXPECT_NE(header.find("element vertex " + std::to_string(samples.size()) + "\n"), std::string::npos);
  EXPECT_NE(header.find("element face " + std::to_string(r.triangles.size()) + "\n"), std::string::npos);
  const char* p = bytes.data() + end + 11;
  ASSERT_EQ(size_t(bytes.data() + bytes.size() - p), samples.size() * 28 + r.triangles.size() * 13);
  for (uint32_t s : samples) {
    float v[6];
    uint32_t chart;
    std::memcpy(v, p, 24);
    std::memcpy(&chart, p + 24, 4);
    p += 28;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(v[k], image.position[s][k]);
    EXPECT_NEAR(std::sqrt(double(v[3]) * v[3] + double(v[4]) * v[4] + double(v[5]) * v[5]), 1.0, 1e-6);
    EXPECT_EQ(chart, image.chart[s]);
  }
  EXPECT_EQ(uint8_t(*p), 3);
}

TEST(Export, ObjHasPositionsNormalsAndFaces) {
  const GeometryImage image = exportTestImage();
  const std::string path = outputPath("export.obj");
  ASSERT_TRUE(exportReconstruction(image, path).ok());
  std::ifstream in(path);
  std::string line;
  std::vector<Float3> v;
  size_t vn = 0, f = 0;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "v") {
      Float3 p;
      ls >> p[0] >> p[1] >> p[2];
      v.push_back(p);
    }
    vn += tag == "vn";
    f += tag == "f";
  }
  const std::vector<uint32_t> samples = usedSamples(image);
  ASSERT_EQ(v.size(), samples.size());
  EXPECT_EQ(vn, samples.size());
  EXPECT_EQ(f, reconstruct(image).triangles.size());
  for (size_t k = 0; k < samples.size(); ++k) EXPECT_EQ(v[k], image.position[samples[k]]);  // shortest round trip
}

void checkGltf(const std::string& path, bool binary, const GeometryImage& image) {
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  const bool ok = binary ? loader.LoadBinaryFromFile(&model, &err, &warn, path)
                         : loader.LoadASCIIFromFile(&model, &err, &warn, path);
  ASSERT_TRUE(ok) << err;
  ASSERT_EQ(model.meshes.size(), 1u);
  ASSERT_EQ(model.meshes[0].primitives.size(), 1u);
  const tinygltf::Primitive& prim = model.meshes[0].primitives[0];
  for (const char* name : {"POSITION", "NORMAL", "_CHART"}) ASSERT_EQ(prim.attributes.count(name), 1u) << name;
  const std::vector<uint32_t> samples = usedSamples(image);
  const tinygltf::Accessor& pos = model.accessors[size_t(prim.attributes.at("POSITION"))];
  EXPECT_EQ(pos.count, samples.size());
  EXPECT_EQ(pos.minValues.size(), 3u);
  EXPECT_EQ(model.accessors[size_t(prim.indices)].count, reconstruct(image).triangles.size() * 3);
  const tinygltf::Accessor& chart = model.accessors[size_t(prim.attributes.at("_CHART"))];
  const tinygltf::BufferView& view = model.bufferViews[size_t(chart.bufferView)];
  const float* c = reinterpret_cast<const float*>(model.buffers[size_t(view.buffer)].data.data() + view.byteOffset +
                                                  chart.byteOffset);
  for (size_t k = 0; k < samples.size(); ++k) EXPECT_EQ(c[k], float(image.chart[samples[k]]));
}

TEST(Export, GltfAndGlbCarryPositionNormalAndChart) {
  const GeometryImage image = exportTestImage();
  ASSERT_TRUE(exportReconstruction(image, outputPath("export.gltf")).ok());
  ASSERT_TRUE(exportReconstruction(image, outputPath("export.glb")).ok());
  checkGltf(outputPath("export.gltf"), false, image);
  checkGltf(outputPath("export.glb"), true, image);
  // The .gltf is self-contained: no external buffer file.
  const std::vector<char> bytes = readBytes(outputPath("export.gltf"));
  EXPECT_NE(std::string(bytes.begin(), bytes.end()).find("data:application/octet-stream;base64,"), std::string::npos);
}

TEST(Export, RejectsUnknownFormatEmptyImageAndMissingDirectory) {
  const GeometryImage image = syntheticSphere(3);
  Status s = exportReconstruction(image, outputPath("export.stl"));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::BadUsage);
  GeometryImage empty = makeGeometryImage(4, 4);
  s = exportReconstruction(empty, outputPath("empty.ply"));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::BadInput);
  EXPECT_FALSE(fs::exists(outputPath("empty.ply")));
  s = exportReconstruction(image, outputPath("no/such/dir/x.glb"));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::Io);
  EXPECT_TRUE(isExportPath("A.GLB"));
  EXPECT_FALSE(isExportPath("a.exr"));
}

// The Khronos glTF validator (npm package gltf-validator), which ./run.sh installs into
// $MCGIM_GLTF_VALIDATOR_DIR (default: the source tree's .cache/gltf-validator). Where node or the package is
// missing the test fails under CI (CI=true) and is skipped elsewhere.
TEST(Export, GltfPassesKhronosValidator) {
  const char* env = std::getenv("MCGIM_GLTF_VALIDATOR_DIR");
  const fs::path prefix =
      env && *env ? fs::path(env) : fs::path(MCGIM_ASSETS_DIR).parent_path() / ".cache/gltf-validator";
  const char* ci = std::getenv("CI");
  const bool required = ci && std::string(ci) == "true";
  std::string missing;
  if (std::system("node --version > /dev/null 2>&1") != 0)
    missing = "node is not installed";
  else if (!fs::exists(prefix / "node_modules" / "gltf-validator" / "package.json"))
    missing = "gltf-validator is not installed in " + prefix.string();
  if (!missing.empty()) {
    if (required) FAIL() << missing << " (./run.sh test installs it)";
    GTEST_SKIP() << missing << " (./run.sh test installs it)";
  }
  const fs::path script = outputPath("validate.js");
  std::ofstream(script) << R"JS(
const validator = require('gltf-validator');
const fs = require('fs');
const path = process.argv[2];
validator.validateBytes(new Uint8Array(fs.readFileSync(path)), {maxIssues: 100})
  .then((report) => {
    const i = report.issues;
    console.log(`${path}: ${i.numErrors} errors, ${i.numWarnings} warnings, ${i.numInfos} infos`);
    for (const m of i.messages) console.log(`  ${m.severity} ${m.code} ${m.message} ${m.pointer || ''}`);
    process.exit(i.numErrors === 0 && i.numWarnings === 0 ? 0 : 1);
  })
  .catch((e) => { console.error(e); process.exit(2); });
)JS";
  for (const GeometryImage& image : {exportTestImage(), syntheticHeightField(17), syntheticTorus(9, 7, 2)}) {
    for (const char* ext : {".gltf", ".glb"}) {
      const std::string path = outputPath(std::string("validate") + ext);
      ASSERT_TRUE(exportReconstruction(image, path).ok());
      const std::string log = outputPath("validate.log");
      const std::string cmd = "NODE_PATH='" + (prefix / "node_modules").string() + "' node '" + script.string() +
                              "' '" + path + "' > '" + log + "' 2>&1";
      const int rc = std::system(cmd.c_str());
      const std::vector<char> out = readBytes(log);
      EXPECT_EQ(rc, 0) << image.source << ext << "\n" << std::string(out.begin(), out.end());
    }
  }
}

// Exported files load back through the project's loaders with the same triangles (loadMesh welds the
// sphere's seams, which changes vertex counts but not triangle counts: the export has no degenerate faces).
void expectLoadsBack(const std::string& ext) {
  const GeometryImage image = exportTestImage();
  const std::string path = outputPath("roundtrip" + ext);
  ASSERT_TRUE(exportReconstruction(image, path).ok());
  LoadOptions options;
  options.make_manifold = false;  // the cut samples of exportTestImage leave a bow-tie vertex
  Result<Mesh> mesh = loadMesh(path, options);
  if (!mesh.ok() && mesh.error().message.find("not supported yet") != std::string::npos)
    GTEST_SKIP() << "loader not implemented yet: " << mesh.error().message;
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->faces.size(), reconstruct(image).triangles.size());
  LoadOptions unreferenced;
  unreferenced.weld = unreferenced.drop_degenerate = unreferenced.drop_duplicate = unreferenced.make_manifold = false;
  EXPECT_EQ(mesh->positions.size(), cleanMesh(reconstructionMesh(image, true), unreferenced).positions.size());
}
TEST(Export, PlyLoadsBackWithSameTriangles) { expectLoadsBack(".ply"); }
TEST(Export, ObjLoadsBackWithSameTriangles) { expectLoadsBack(".obj"); }
TEST(Export, GltfLoadsBackWithSameTriangles) { expectLoadsBack(".gltf"); }
TEST(Export, GlbLoadsBackWithSameTriangles) { expectLoadsBack(".glb"); }

}  // namespace
}  // namespace mcgim
