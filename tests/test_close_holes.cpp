// Mesh holes too small for the budget closed before chartification (close_holes.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "close_holes.h"
#include "procedural.h"

namespace mcgim {
namespace {

// The unit icosphere (1280 faces) with faces 100 and 700 removed (two one-face holes, perimeter about 0.4) and
// the fan of vertex 5 (a hole of 5 or 6 edges, perimeter about 0.8).
Mesh holedSphere() {
  Mesh m = makeIcosphere(3);
  std::vector<Face> kept;
  for (size_t f = 0; f < m.faces.size(); ++f) {
    const Face& t = m.faces[f];
    if (f == 100 || f == 700 || std::find(t.begin(), t.end(), 5u) != t.end()) continue;
    kept.push_back(t);
  }
  m.faces = kept;
  return m;
}

double signedVolume(const Mesh& m) {
  double v = 0;
  for (const Face& f : m.faces) v += dot(m.positions[f[0]], cross(m.positions[f[1]], m.positions[f[2]])) / 6;
  return v;
}

// Faces as vertex cycles starting at their smallest vertex, sorted: equal for the same oriented faces.
std::vector<Face> canonicalFaces(const Mesh& m) {
  std::vector<Face> out;
  for (Face f : m.faces) {
    std::rotate(f.begin(), std::min_element(f.begin(), f.end()), f.end());
    out.push_back(f);
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(CloseHoles, HolesTooSmallForTheBudgetCloseIntoAManifoldConsistentlyWoundSurface) {
  const Mesh m = holedSphere();
  ASSERT_EQ(measureMesh(m).boundary_loops, 3u);
  const ClosedHoles c = closeSmallHoles(m, buildTopology(m), 256);
  EXPECT_EQ(c.holes, 3u);
  ASSERT_FALSE(c.mesh.faces.empty());
  // The input first, unchanged; then the fill.
  ASSERT_EQ(c.mesh.faces.size(), m.faces.size() + c.faces_added);
  EXPECT_TRUE(std::equal(m.faces.begin(), m.faces.end(), c.mesh.faces.begin()));
  EXPECT_TRUE(std::equal(m.positions.begin(), m.positions.end(), c.mesh.positions.begin()));
  const Topology t = buildTopology(c.mesh);
  std::string why;
  EXPECT_TRUE(validateTopology(c.mesh, t, &why)) << why;
  const MeshStats s = measureMesh(c.mesh);
  EXPECT_EQ(s.boundary_loops, 0u);
  EXPECT_EQ(s.genus, 0);
  // Wound like the sphere (outward): the volume is the whole sphere's, within the fan's flattening of the hole.
  const Mesh full = makeIcosphere(3);
  EXPECT_NEAR(signedVolume(c.mesh), signedVolume(full), 1e-3 * signedVolume(full));
  // A hole of one face closes with that face, oriented as it was.
  Mesh without_fan = makeIcosphere(3);
  std::vector<Face> kept;
  for (size_t f = 0; f < without_fan.faces.size(); ++f)
    if (f != 100 && f != 700) kept.push_back(without_fan.faces[f]);
  const Mesh two_holes = [&] {
    Mesh h = without_fan;
    h.faces = kept;
    return h;
  }();
  const ClosedHoles c2 = closeSmallHoles(two_holes, buildTopology(two_holes), 256);
  EXPECT_EQ(c2.holes, 2u);
  EXPECT_EQ(c2.faces_added, 2u);
  EXPECT_EQ(canonicalFaces(c2.mesh), canonicalFaces(without_fan));
}

TEST(CloseHoles, OnlyLoopsExpectedBelowMinSamplesClose) {
  const Mesh m = holedSphere();
  const Topology t = buildTopology(m);
  // At 65536 samples every hole is tens of samples around: all stay open.
  EXPECT_EQ(closeSmallHoles(m, t, 65536).holes, 0u);
  EXPECT_TRUE(closeSmallHoles(m, t, 65536).mesh.faces.empty());
  // At 1024 the one-face holes get about 3 samples, the fan's about 6: between them, only the one-face holes.
  CloseHolesOptions o;
  o.min_samples = 4.5;
  const ClosedHoles c = closeSmallHoles(m, t, 1024, o);
  EXPECT_EQ(c.holes, 2u);
  EXPECT_EQ(c.faces_added, 2u);
  EXPECT_EQ(measureMesh(c.mesh).boundary_loops, 1u);
  // min_samples 0 and budget 0 close nothing.
  o.min_samples = 0;
  EXPECT_EQ(closeSmallHoles(m, t, 256, o).holes, 0u);
  EXPECT_EQ(closeSmallHoles(m, t, 0).holes, 0u);
}

TEST(CloseHoles, TheDecisionIsScaleFree) {
  Mesh m = holedSphere();
  const ClosedHoles at_unit = closeSmallHoles(m, buildTopology(m), 1024, {4.5});
  for (double scale : {1e-4, 1e5}) {
    Mesh s = m;
    for (Vec3& p : s.positions) p = p * scale;
    const ClosedHoles c = closeSmallHoles(s, buildTopology(s), 1024, {4.5});
    EXPECT_EQ(c.holes, at_unit.holes) << scale;
    EXPECT_EQ(c.faces_added, at_unit.faces_added) << scale;
  }
}

TEST(CloseHoles, RimsOfOpenPartsAndCracksStayOpen) {
  // A hemisphere's rim, a grid's border, a lone triangle's edges: each the shape of its part, not a hole, kept
  // even at a budget of one sample.
  for (const Mesh& part : {makeHemisphere(3), makeGrid(2, 2), [] {
                             Mesh t;
                             t.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
                             t.faces = {{0, 1, 2}};
                             return t;
                           }()}) {
    const ClosedHoles c = closeSmallHoles(part, buildTopology(part), 1);
    EXPECT_EQ(c.holes, 0u) << part.source;
    EXPECT_EQ(c.kept_small, 1u) << part.source;
  }
  // A crack: in a 40×40 grid, a row of quads squashed to 1/1000 of their height and ten of them removed. Its loop
  // is long and encloses almost nothing.
  Mesh grid = makeGrid(40, 40);
  for (Vec3& p : grid.positions)
    if (p.y > 20.5 / 40) p.y -= 0.999 / 40;
  std::vector<Face> kept;
  for (size_t f = 0; f < grid.faces.size(); ++f) {
    const size_t quad = f / 2, i = quad % 40, j = quad / 40;
    if (j == 20 && i >= 15 && i < 25) continue;
    kept.push_back(grid.faces[f]);
  }
  grid.faces = kept;
  ASSERT_EQ(measureMesh(grid).boundary_loops, 2u);
  const ClosedHoles c = closeSmallHoles(grid, buildTopology(grid), 64);
  EXPECT_EQ(c.holes, 0u);
  EXPECT_EQ(c.kept_small, 1u);  // the crack (about 3 samples); the border gets about 28
}

TEST(CloseHoles, CornerUvsOfTheFillAreTheLoopCornersAndTheirMean) {
  Mesh m = holedSphere();
  for (const Face& f : m.faces)
    for (uint32_t v : f) m.corner_uvs.push_back({m.positions[v].x, m.positions[v].y});
  const ClosedHoles c = closeSmallHoles(m, buildTopology(m), 256);
  ASSERT_EQ(c.holes, 3u);
  ASSERT_EQ(c.mesh.corner_uvs.size(), 3 * c.mesh.faces.size());
  EXPECT_TRUE(std::equal(m.corner_uvs.begin(), m.corner_uvs.end(), c.mesh.corner_uvs.begin(),
                         [](Vec2 a, Vec2 b) { return a.x == b.x && a.y == b.y; }));
  // Here every corner's uv is its position's x, y, and the fan's centre is the mean of the corners.
  for (size_t f = m.faces.size(); f < c.mesh.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Vec3& p = c.mesh.positions[c.mesh.faces[f][k]];
      const Vec2& uv = c.mesh.corner_uvs[3 * f + k];
      EXPECT_NEAR(uv.x, p.x, 1e-12);
      EXPECT_NEAR(uv.y, p.y, 1e-12);
    }
}

}  // namespace
}  // namespace mcgim
