// Mesh input: loaders, clean-up, topology and statistics (mesh.h), procedural meshes (procedural.h).
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "mesh.h"
#include "procedural.h"

using namespace mcgim;

namespace {

std::string asset(const std::string& name) { return std::string(MCGIM_ASSETS_DIR) + "/" + name; }
std::string badFile(const std::string& name) { return std::string(MCGIM_TEST_DATA_DIR) + "/bad/" + name; }
std::string outputFile(const std::string& name) {
  std::filesystem::create_directories(MCGIM_TEST_OUTPUT_DIR);
  return std::string(MCGIM_TEST_OUTPUT_DIR) + "/" + name;
}

// Asserts the invariants every cleaned mesh has: consistent halfedges and no non-manifold elements left.
void expectManifold(const Mesh& mesh) {
  Topology t = buildTopology(mesh);
  std::string why;
  EXPECT_TRUE(validateTopology(mesh, t, &why)) << mesh.source << ": " << why;
  MeshStats s = measureMesh(mesh);
  EXPECT_EQ(s.nonmanifold_edges, 0u) << mesh.source;
  EXPECT_EQ(s.nonmanifold_vertices, 0u) << mesh.source;
}

// Signed volume (divergence theorem): positive for a closed surface wound counter-clockwise from outside.
double signedVolume(const Mesh& m) {
  double v = 0;
  for (const Face& f : m.faces) v += dot(m.positions[f[0]], cross(m.positions[f[1]], m.positions[f[2]])) / 6;
  return v;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------------
// Procedural meshes

TEST(Procedural, IcosphereIsClosedGenus0WithKnownCounts) {
  for (int s = 0; s <= 3; ++s) {
    Mesh m = makeIcosphere(s);
    MeshStats st = measureMesh(m);
    size_t p = size_t(1) << (2 * s);
    EXPECT_EQ(st.vertices, 10 * p + 2);
    EXPECT_EQ(st.faces, 20 * p);
    EXPECT_EQ(st.euler, 2);
    EXPECT_EQ(st.genus, 0);
    EXPECT_EQ(st.boundary_edges, 0u);
    EXPECT_EQ(st.components, 1u);
    for (Vec3 q : m.positions) EXPECT_NEAR(length(q), 1.0, 1e-12);
    EXPECT_GT(signedVolume(m), 0);
    expectManifold(m);
  }
  // Volume approaches 4π/3 from below.
  double v = signedVolume(makeIcosphere(4));
  EXPECT_LT(v, 4 * std::numbers::pi / 3);
  EXPECT_GT(v, 0.99 * 4 * std::numbers::pi / 3);
}

TEST(Procedural, TorusIsClosedGenus1) {
  Mesh m = makeTorus(1.0, 0.3, 24, 12);
  MeshStats s = measureMesh(m);
  EXPECT_EQ(s.vertices, 24u * 12u);
  EXPECT_EQ(s.faces, 2u * 24u * 12u);
  EXPECT_EQ(s.euler, 0);
  EXPECT_EQ(s.genus, 1);
  EXPECT_EQ(s.boundary_edges, 0u);
  // Volume 2π²Rr², approached from below by the inscribed polyhedron.
  double exact = 2 * std::numbers::pi * std::numbers::pi * 1.0 * 0.09;
  EXPECT_GT(signedVolume(m), 0.9 * exact);
  EXPECT_LT(signedVolume(m), exact);
  expectManifold(m);
}

TEST(Procedural, Genus3IsClosedGenus3) {
  for (int res : {1, 2, 3}) {
    Mesh m = makeGenus3(res);
    MeshStats s = measureMesh(m);
    EXPECT_EQ(s.genus, 3) << res;
    EXPECT_EQ(s.euler, -4) << res;
    EXPECT_EQ(s.components, 1u);
    EXPECT_EQ(s.boundary_edges, 0u);
    // 21 cells minus 3 holes, one cell thick.
    EXPECT_NEAR(signedVolume(m), 18.0, 1e-9);
    expectManifold(m);
  }
}

TEST(Procedural, GridIsAnOpenDisk) {
  Mesh m = makeGrid(5, 3);
  MeshStats s = measureMesh(m);
  EXPECT_EQ(s.vertices, 6u * 4u);
  EXPECT_EQ(s.faces, 2u * 5u * 3u);
  EXPECT_EQ(s.boundary_edges, 2u * (5u + 3u));
  EXPECT_EQ(s.boundary_loops, 1u);
  EXPECT_EQ(s.euler, 1);
  EXPECT_EQ(s.genus, 0);
  EXPECT_NEAR(s.area, 1.0, 1e-12);
  for (Vec3 n : vertexNormals(m)) EXPECT_NEAR(n.z, 1.0, 1e-12);
  expectManifold(m);
}

TEST(Procedural, HemisphereIsAnOpenDiskFacingOutward) {
  for (int res : {1, 2, 5}) {
    Mesh m = makeHemisphere(res);
    MeshStats s = measureMesh(m);
    EXPECT_EQ(s.vertices, size_t(3 * res * (res + 1) + 1));
    EXPECT_EQ(s.faces, size_t(6 * res * res));
    EXPECT_EQ(s.boundary_edges, size_t(6 * res));
    EXPECT_EQ(s.boundary_loops, 1u);
    EXPECT_EQ(s.genus, 0);
    EXPECT_EQ(s.euler, 1);
    std::vector<Vec3> n = vertexNormals(m);
    for (size_t v = 0; v < n.size(); ++v) EXPECT_GT(dot(n[v], m.positions[v]), 0.5);
    expectManifold(m);
  }
  EXPECT_NEAR(measureMesh(makeHemisphere(40)).area, 2 * std::numbers::pi, 0.01 * 2 * std::numbers::pi);
}

TEST(Procedural, CylinderPatchIsOpen) {
  Mesh patch = makeCylinderPatch(1.0, 2.0, std::numbers::pi, 8, 4);
  MeshStats s = measureMesh(patch);
  EXPECT_EQ(s.boundary_loops, 1u);
  EXPECT_EQ(s.boundary_edges, 2u * (8u + 4u));
  EXPECT_EQ(s.euler, 1);
  EXPECT_EQ(s.genus, 0);
  expectManifold(patch);
  Mesh tube = makeCylinderPatch(1.0, 2.0, 2 * std::numbers::pi, 16, 4);
  s = measureMesh(tube);
  EXPECT_EQ(s.boundary_loops, 2u);
  EXPECT_EQ(s.boundary_edges, 2u * 16u);
  EXPECT_EQ(s.euler, 0);
  EXPECT_EQ(s.genus, 0);
  std::vector<Vec3> n = vertexNormals(tube);
  for (size_t v = 0; v < n.size(); ++v) EXPECT_GT(dot(n[v], Vec3{tube.positions[v].x, tube.positions[v].y, 0}), 0.5);
  expectManifold(tube);
}

// ---------------------------------------------------------------------------------------------------------
// Assets (figures from assets/README.md)

TEST(Assets, HorseIsClosedGenus0) {
  LoadReport r;
  auto m = loadMesh(asset("horse.ply"), {}, &r);
  ASSERT_TRUE(m) << m.error().message;
  MeshStats s = measureMesh(*m);
  EXPECT_EQ(r.input_vertices, 48485u);
  EXPECT_EQ(r.input_faces, 96966u);
  EXPECT_EQ(s.vertices, 48485u);
  EXPECT_EQ(s.faces, 96966u);
  EXPECT_EQ(s.components, 1u);
  EXPECT_EQ(s.genus, 0);
  EXPECT_EQ(s.boundary_edges, 0u);
  expectManifold(*m);
}

TEST(Assets, CowHasOneNonManifoldVertex) {
  LoadReport r;
  auto m = loadMesh(asset("cow.ply"), {}, &r);
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ(r.input_vertices, 2903u);
  EXPECT_EQ(r.input_faces, 5804u);
  EXPECT_EQ(r.nonmanifold_vertices, 1u);
  expectManifold(*m);
}

TEST(Assets, RockerArmIsClosedGenus1) {
  LoadReport r;
  auto m = loadMesh(asset("rocker-arm.off"), {}, &r);
  ASSERT_TRUE(m) << m.error().message;
  MeshStats s = measureMesh(*m);
  EXPECT_EQ(s.vertices, 10044u);
  EXPECT_EQ(s.faces, 20088u);
  EXPECT_EQ(s.genus, 1);
  EXPECT_EQ(s.boundary_edges, 0u);
  expectManifold(*m);
}

TEST(BadInput, MissingFileIsAnIoError) {
  auto m = loadMesh(badFile("does_not_exist.ply"));
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().code, ErrorCode::Io);
  EXPECT_NE(m.error().message.find("does_not_exist.ply"), std::string::npos);
  (void)outputFile;
}
