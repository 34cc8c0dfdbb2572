// Mesh input: loaders, clean-up, topology and statistics (mesh.h), procedural meshes (procedural.h).
#include <gtest/gtest.h>
#include <unistd.h>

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
  return std::string(MCGIM_TEST_OUTPUT_DIR) + "/mesh_io_" + name;  // prefixed: the folder is shared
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

TEST(ProceduralMesh, IcosphereIsClosedGenus0WithKnownCounts) {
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

TEST(ProceduralMesh, TorusIsClosedGenus1) {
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

TEST(ProceduralMesh, Genus3IsClosedGenus3) {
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

TEST(ProceduralMesh, GridIsAnOpenDisk) {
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

TEST(ProceduralMesh, HemisphereIsAnOpenDiskFacingOutward) {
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

TEST(ProceduralMesh, CylinderPatchIsOpen) {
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
// Clean-up on small hand-made meshes

namespace {
Mesh fromArrays(std::vector<Vec3> p, std::vector<Face> f) {
  Mesh m;
  m.positions = std::move(p);
  m.faces = std::move(f);
  m.source = "hand-made";
  return m;
}
// A tetrahedron wound outward, scaled by s and moved by t.
Mesh tetrahedron(double s = 1, Vec3 t = {}) {
  return fromArrays({t, t + Vec3{s, 0, 0}, t + Vec3{0, s, 0}, t + Vec3{0, 0, s}},
                    {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}});
}
Mesh concatenate(const Mesh& a, const Mesh& b) {
  Mesh m = a;
  uint32_t base = uint32_t(a.positions.size());
  m.positions.insert(m.positions.end(), b.positions.begin(), b.positions.end());
  for (Face f : b.faces) m.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
  return m;
}
}  // namespace

TEST(MeshCleanUp, WeldMergesIdenticalPositionsOnly) {
  // Two triangles of a square with their shared edge duplicated, plus a vertex 1 ulp away from a corner.
  double near_one = std::nextafter(1.0, 2.0);
  Mesh m = fromArrays({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 0, 0}, {1, 1, 0}, {0, 1, 0}, {near_one, 0, 0}},
                      {{0, 1, 2}, {3, 4, 5}, {6, 2, 1}});
  LoadOptions weld_only;
  weld_only.drop_unreferenced = weld_only.drop_degenerate = weld_only.drop_duplicate = false;
  weld_only.make_manifold = false;
  LoadReport r;
  Mesh c = cleanMesh(m, weld_only, &r);
  EXPECT_EQ(r.welded_vertices, 2u);
  EXPECT_EQ(c.positions.size(), 5u);
  MeshStats s = measureMesh(c);
  EXPECT_EQ(s.components, 1u);
  EXPECT_EQ(s.faces, 3u);
}

TEST(MeshCleanUp, DegenerateFacesAreDroppedAtAnyScale) {
  for (double scale : {1e-6, 1.0, 1e6}) {
    // A repeated vertex, three exactly collinear corners, and a thin but valid triangle (height 1e-6 of
    // its length) that must survive.
    Mesh m = fromArrays({Vec3{0, 0, 0} * scale, Vec3{1, 0, 0} * scale, Vec3{2, 0, 0} * scale, Vec3{1, 1e-6, 0} * scale,
                         Vec3{0, 1, 0} * scale},
                        {{0, 1, 1}, {0, 1, 2}, {0, 2, 3}, {0, 1, 4}});
    LoadReport r;
    Mesh c = cleanMesh(m, {}, &r);
    EXPECT_EQ(r.degenerate_faces, 2u) << scale;
    EXPECT_EQ(c.faces.size(), 2u) << scale;
  }
}

TEST(MeshCleanUp, DuplicateFacesAreDroppedWhateverTheirWinding) {
  Mesh m = tetrahedron();
  m.faces.push_back({1, 0, 3});  // reversed copy of face 1
  m.faces.push_back({3, 1, 2});  // rotated copy of face 3
  LoadReport r;
  Mesh c = cleanMesh(m, {}, &r);
  EXPECT_EQ(r.duplicate_faces, 2u);
  EXPECT_EQ(c.faces.size(), 4u);
  MeshStats s = measureMesh(c);
  EXPECT_EQ(s.genus, 0);
  EXPECT_EQ(s.boundary_edges, 0u);
}

TEST(MeshCleanUp, UnreferencedVerticesAreDroppedAndUvsFollowFaces) {
  Mesh m = tetrahedron();
  m.positions.insert(m.positions.begin(), Vec3{5, 5, 5});  // unreferenced, shifts every index
  for (Face& f : m.faces)
    for (uint32_t& v : f) ++v;
  m.faces.push_back({1, 2, 2});  // degenerate: its UVs must go with it
  for (size_t f = 0; f < m.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) m.corner_uvs.push_back({double(f), double(k)});
  LoadReport r;
  Mesh c = cleanMesh(m, {}, &r);
  EXPECT_EQ(r.unreferenced_vertices, 1u);
  EXPECT_EQ(r.degenerate_faces, 1u);
  ASSERT_EQ(c.positions.size(), 4u);
  EXPECT_EQ(c.positions[0], (Vec3{0, 0, 0}));
  ASSERT_EQ(c.corner_uvs.size(), 12u);
  for (size_t f = 0; f < 4; ++f) EXPECT_EQ(c.corner_uvs[3 * f].x, double(f));
}

TEST(MeshCleanUp, EdgeWithThreeFacesIsSplit) {
  // Three fins on the edge (0,1).
  Mesh m = fromArrays({{0, 0, 0}, {0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {-1, -1, 0}}, {{0, 1, 2}, {1, 0, 3}, {1, 0, 4}});
  EXPECT_EQ(measureMesh(m).nonmanifold_edges, 1u);
  LoadReport r;
  Mesh c = cleanMesh(m, {}, &r);
  EXPECT_EQ(r.nonmanifold_edges, 1u);
  EXPECT_GT(r.split_vertices, 0u);
  expectManifold(c);
  EXPECT_EQ(c.faces.size(), 3u);
}

TEST(MeshCleanUp, InconsistentlyWoundEdgeIsSplit) {
  Mesh m = fromArrays({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}}, {{0, 1, 2}, {0, 1, 3}});
  LoadReport r;
  Mesh c = cleanMesh(m, {}, &r);
  EXPECT_EQ(r.nonmanifold_edges, 1u);
  expectManifold(c);
  EXPECT_EQ(measureMesh(c).components, 2u);
}

TEST(MeshCleanUp, BowtieVertexIsSplit) {
  Mesh m = fromArrays({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}}, {{0, 1, 2}, {0, 3, 4}});
  MeshStats before = measureMesh(m);
  EXPECT_EQ(before.nonmanifold_vertices, 1u);
  EXPECT_EQ(before.nonmanifold_edges, 0u);
  LoadReport r;
  Mesh c = cleanMesh(m, {}, &r);
  EXPECT_EQ(r.nonmanifold_vertices, 1u);
  EXPECT_EQ(r.split_vertices, 1u);
  EXPECT_EQ(c.positions.size(), 6u);
  expectManifold(c);
}

TEST(MeshCleanUp, TetrahedraSharingAVertexBecomeTwoSpheres) {
  Mesh m = concatenate(tetrahedron(), tetrahedron(-1.0));  // mirrored copy: wound inward, shares vertex 0
  for (Face& f : m.faces)
    if (f[0] >= 4) std::swap(f[1], f[2]);
  LoadReport r;
  Mesh c = cleanMesh(m, {}, &r);
  EXPECT_EQ(r.welded_vertices, 1u);
  EXPECT_EQ(r.nonmanifold_vertices, 1u);
  EXPECT_EQ(r.split_vertices, 1u);
  MeshStats s = measureMesh(c);
  EXPECT_EQ(s.components, 2u);
  EXPECT_EQ(s.euler, 4);
  EXPECT_EQ(s.genus, 0);
  expectManifold(c);
}

TEST(MeshTopology, FansAreCounterClockwiseAndTwinsMutual) {
  for (const Mesh& m : {makeIcosphere(2), makeHemisphere(4), makeGenus3(2), makeTorus(1, 0.5, 8, 6)}) {
    Topology t = buildTopology(m);
    std::string why;
    ASSERT_TRUE(validateTopology(m, t, &why)) << m.source << ": " << why;
    for (size_t v = 0; v < m.positions.size(); ++v)
      for (uint32_t i = t.vertex_offsets[v]; i + 1 < t.vertex_offsets[v + 1]; ++i)
        EXPECT_EQ(t.vertex_halfedges[i + 1], t.twin[Topology::prev(t.vertex_halfedges[i])]) << m.source;
  }
}

TEST(MeshTopology, ValidateRejectsBrokenTwins) {
  Mesh m = makeIcosphere(1);
  Topology t = buildTopology(m);
  std::swap(t.twin[0], t.twin[1]);
  EXPECT_FALSE(validateTopology(m, t));
  Topology u = buildTopology(m);
  u.twin[5] = Topology::kNone;
  EXPECT_FALSE(validateTopology(m, u));
}

TEST(MeshStatistics, GenusSumsOverComponents) {
  MeshStats s = measureMesh(concatenate(makeGenus3(1), makeTorus(1, 0.3, 12, 8)));
  EXPECT_EQ(s.components, 2u);
  EXPECT_EQ(s.genus, 4);
  EXPECT_EQ(s.euler, -4);
  MeshStats t = measureMesh(concatenate(makeGrid(2, 2), makeHemisphere(2)));
  EXPECT_EQ(t.components, 2u);
  EXPECT_EQ(t.boundary_loops, 2u);
  EXPECT_EQ(t.genus, 0);
  EXPECT_EQ(t.euler, 2);
}

// ---------------------------------------------------------------------------------------------------------
// Assets (figures from assets/README.md)

namespace {
struct Loaded {
  Mesh mesh;
  LoadReport report;
  MeshStats stats;
};
Loaded load(const std::string& name, const LoadOptions& options = {}) {
  Loaded l;
  auto m = loadMesh(asset(name), options, &l.report);
  EXPECT_TRUE(m) << (m ? std::string() : m.error().message);
  if (m) {
    l.mesh = std::move(m.value());
    l.stats = measureMesh(l.mesh);
  }
  return l;
}
}  // namespace

TEST(MeshAssets, HorseIsClosedGenus0) {
  Loaded l = load("horse.ply");
  EXPECT_EQ(l.report.input_vertices, 48485u);
  EXPECT_EQ(l.report.input_faces, 96966u);
  EXPECT_EQ(l.stats.vertices, 48485u);
  EXPECT_EQ(l.stats.faces, 96966u);
  EXPECT_EQ(l.stats.components, 1u);
  EXPECT_EQ(l.stats.genus, 0);
  EXPECT_EQ(l.stats.boundary_edges, 0u);
  EXPECT_NEAR(l.stats.bbox.diagonal(), 0.25, 0.01);
  expectManifold(l.mesh);
}

TEST(MeshAssets, BunnyHasFiveHolesAndUnreferencedVertices) {
  Loaded l = load("stanford-bunny.obj");
  EXPECT_EQ(l.report.input_vertices, 35947u);
  EXPECT_EQ(l.report.input_faces, 69451u);
  EXPECT_EQ(l.report.unreferenced_vertices, 1113u);
  EXPECT_EQ(l.stats.vertices, 35947u - 1113u);
  EXPECT_EQ(l.stats.boundary_edges, 223u);
  EXPECT_EQ(l.stats.boundary_loops, 5u);
  EXPECT_EQ(l.stats.genus, 0);
  EXPECT_EQ(l.stats.components, 1u);
  expectManifold(l.mesh);
}

TEST(MeshAssets, FandiskObjAndGltfAreTheSameClosedSurface) {
  for (const char* name : {"fandisk.obj", "fandisk.gltf"}) {
    Loaded l = load(name);
    EXPECT_EQ(l.stats.vertices, 6475u) << name;
    EXPECT_EQ(l.stats.faces, 12946u) << name;
    EXPECT_EQ(l.stats.boundary_edges, 0u) << name;
    EXPECT_EQ(l.stats.genus, 0) << name;
    EXPECT_EQ(l.stats.components, 1u) << name;
    expectManifold(l.mesh);
  }
}

TEST(MeshAssets, RockerArmIsClosedGenus1) {
  Loaded l = load("rocker-arm.off");
  EXPECT_EQ(l.stats.vertices, 10044u);
  EXPECT_EQ(l.stats.faces, 20088u);
  EXPECT_EQ(l.stats.genus, 1);
  EXPECT_EQ(l.stats.boundary_edges, 0u);
  EXPECT_EQ(l.stats.components, 1u);
  expectManifold(l.mesh);
}

TEST(MeshAssets, TeapotHasFourComponentsAndNonManifoldVertices) {
  Loaded l = load("teapot.obj");
  EXPECT_EQ(l.report.input_vertices, 3644u);
  EXPECT_EQ(l.report.input_faces, 6320u);
  EXPECT_GT(l.report.welded_vertices, 0u);
  EXPECT_GT(l.report.nonmanifold_vertices, 0u);
  EXPECT_EQ(l.stats.components, 4u);
  EXPECT_EQ(l.stats.boundary_edges, 160u);
  expectManifold(l.mesh);
}

TEST(MeshAssets, SpotObjIsClosedGenus0WithUvs) {
  Loaded l = load("spot.obj");
  EXPECT_EQ(l.stats.vertices, 2930u);
  EXPECT_EQ(l.stats.faces, 5856u);
  EXPECT_EQ(l.stats.boundary_edges, 0u);
  EXPECT_EQ(l.stats.genus, 0);
  EXPECT_EQ(l.mesh.corner_uvs.size(), 3u * 5856u);
  expectManifold(l.mesh);
}

TEST(MeshAssets, SpotGlbWeldsToTheSpotObjSurface) {
  Loaded glb = load("spot.glb");
  Loaded obj = load("spot.obj");
  EXPECT_EQ(glb.report.input_vertices, 3225u);
  EXPECT_EQ(glb.report.welded_vertices, 3225u - 2930u);
  EXPECT_EQ(glb.stats.vertices, obj.stats.vertices);
  EXPECT_EQ(glb.stats.faces, obj.stats.faces);
  EXPECT_EQ(glb.stats.edges, obj.stats.edges);
  EXPECT_EQ(glb.stats.boundary_edges, 0u);
  EXPECT_EQ(glb.stats.genus, obj.stats.genus);
  EXPECT_EQ(glb.stats.components, 1u);
  EXPECT_EQ(glb.mesh.corner_uvs.size(), 3u * 5856u);
  EXPECT_FALSE(glb.mesh.texture_data.empty());
  expectManifold(glb.mesh);
  // Same triangles: map every glb vertex to the obj vertex at the same position (float data in both).
  auto sortedTriangles = [](const Mesh& m) {
    std::vector<std::array<double, 9>> t;
    for (const Face& f : m.faces) {
      std::array<Vec3, 3> c = {m.positions[f[0]], m.positions[f[1]], m.positions[f[2]]};
      auto less = [](Vec3 a, Vec3 b) { return std::tie(a.x, a.y, a.z) < std::tie(b.x, b.y, b.z); };
      std::rotate(c.begin(), std::min_element(c.begin(), c.end(), less), c.end());  // keeps winding
      t.push_back({c[0].x, c[0].y, c[0].z, c[1].x, c[1].y, c[1].z, c[2].x, c[2].y, c[2].z});
    }
    std::sort(t.begin(), t.end());
    return t;
  };
  EXPECT_TRUE(sortedTriangles(glb.mesh) == sortedTriangles(obj.mesh));
}

TEST(MeshAssets, CowHasOneNonManifoldVertex) {
  Loaded l = load("cow.ply");
  EXPECT_EQ(l.report.input_vertices, 2903u);
  EXPECT_EQ(l.report.input_faces, 5804u);
  EXPECT_EQ(l.report.nonmanifold_vertices, 1u);
  EXPECT_EQ(l.report.nonmanifold_edges, 0u);
  EXPECT_EQ(l.report.split_vertices, 1u);
  expectManifold(l.mesh);
}

TEST(MeshAssets, WoodyHasOneHole) {
  Loaded l = load("woody.obj");
  EXPECT_EQ(l.stats.vertices, 694u);
  EXPECT_EQ(l.stats.faces, 1267u);
  EXPECT_EQ(l.stats.boundary_loops, 1u);
  EXPECT_EQ(l.stats.genus, 0);
  expectManifold(l.mesh);
}

TEST(MeshAssets, WeldOnlyKeepsTheRawCounts) {
  LoadOptions raw;
  raw.drop_unreferenced = raw.drop_degenerate = raw.drop_duplicate = raw.make_manifold = false;
  Loaded bunny = load("stanford-bunny.obj", raw);
  EXPECT_EQ(bunny.stats.vertices, 35947u);
  Loaded cow = load("cow.ply", raw);
  EXPECT_EQ(cow.stats.nonmanifold_vertices, 1u);
  Loaded teapot = load("teapot.obj", raw);
  EXPECT_GT(teapot.stats.nonmanifold_vertices, 0u);
  EXPECT_EQ(teapot.stats.boundary_edges, 160u);
}

// ---------------------------------------------------------------------------------------------------------
// Formats

namespace {
// Test-local PLY writer with a layout unlike the assets': extra properties around x, y, z, a configurable
// list type, and an extra element after the faces. Positions are written as float.
void writePly(const std::string& path, const Mesh& m, const std::string& format) {
  std::ofstream out(path, std::ios::binary);
  out << "ply\nformat " << format << " 1.0\ncomment written by test_mesh_io\n";
  out << "element vertex " << m.positions.size() << "\nproperty uchar red\nproperty float x\nproperty float y\n"
      << "property double confidence\nproperty float z\n";
  out << "element face " << m.faces.size() << "\nproperty " << (format == "ascii" ? "list uchar int" : "list int uint")
      << " vertex_indices\nproperty short flags\n";
  out << "element extra 2\nproperty list uchar float values\nend_header\n";
  const bool big = format == "binary_big_endian";
  auto put = [&](auto v) {
    char b[sizeof v];
    std::memcpy(b, &v, sizeof v);
    if (big) std::reverse(b, b + sizeof v);
    out.write(b, sizeof v);
  };
  for (Vec3 p : m.positions) {
    if (format == "ascii") {
      char line[160];
      std::snprintf(line, sizeof line, "7 %.9g %.9g 0.5 %.9g\n", double(float(p.x)), double(float(p.y)),
                    double(float(p.z)));
      out << line;
    } else {
      put(uint8_t(7));
      put(float(p.x));
      put(float(p.y));
      put(0.5);
      put(float(p.z));
    }
  }
  for (const Face& f : m.faces) {
    if (format == "ascii") {
      out << "3 " << f[0] << " " << f[1] << " " << f[2] << " -3\n";
    } else {
      put(int32_t(3));
      for (uint32_t v : f) put(v);
      put(int16_t(-3));
    }
  }
  for (int e = 0; e < 2; ++e) {
    if (format == "ascii") {
      out << "2 1.5 2.5\n";
    } else {
      put(uint8_t(2));
      put(1.5f);
      put(2.5f);
    }
  }
}

Mesh loadOk(const std::string& path, LoadReport* report = nullptr) {
  auto m = loadMesh(path, {}, report);
  EXPECT_TRUE(m) << (m ? std::string() : m.error().message);
  return m ? std::move(m.value()) : Mesh{};
}
}  // namespace

TEST(MeshFormats, PlyInBothByteOrdersAndAsciiLoadsTheSameMesh) {
  Mesh torus = makeTorus(1.0, 0.35, 20, 10);
  std::vector<Mesh> loaded;
  for (const char* format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
    std::string path = outputFile(std::string("torus_") + format + ".ply");
    writePly(path, torus, format);
    loaded.push_back(loadOk(path));
  }
  ASSERT_EQ(loaded[0].faces.size(), torus.faces.size());
  for (size_t v = 0; v < torus.positions.size(); ++v)
    EXPECT_NEAR(length(loaded[0].positions[v] - torus.positions[v]), 0, 1e-6);
  for (size_t i = 1; i < loaded.size(); ++i) {
    EXPECT_EQ(loaded[i].positions, loaded[0].positions);
    EXPECT_EQ(loaded[i].faces, loaded[0].faces);
  }
  EXPECT_EQ(measureMesh(loaded[2]).genus, 1);
}

TEST(MeshFormats, PolygonsAreFanTriangulated) {
  std::string path = outputFile("grid_quads.off");
  {
    std::ofstream out(path);
    out << "OFF\n# a 3x2 grid of quads\n12 6 0\n";
    for (int j = 0; j <= 2; ++j)
      for (int i = 0; i <= 3; ++i) out << i << " " << j << " 0\n";
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 3; ++i)
        out << "4 " << j * 4 + i << " " << j * 4 + i + 1 << " " << (j + 1) * 4 + i + 1 << " " << (j + 1) * 4 + i
            << "\n";
  }
  LoadReport r;
  Mesh m = loadOk(path, &r);
  EXPECT_EQ(r.polygons_triangulated, 6u);
  EXPECT_EQ(m.faces.size(), 12u);
  MeshStats s = measureMesh(m);
  EXPECT_EQ(s.boundary_edges, 10u);
  EXPECT_NEAR(s.area, 6.0, 1e-12);
  for (Vec3 n : vertexNormals(m)) EXPECT_NEAR(n.z, 1.0, 1e-12);

  std::string obj = outputFile("pentagon.obj");
  {
    std::ofstream out(obj);
    out << "v 0 0 0\nv 2 0 0\nv 3 1 0\nv 1 2 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0 0.5\nf 1/1 2/2 3/3 4/4 "
           "5/5\n";
  }
  Mesh p = loadOk(obj, &r);
  EXPECT_EQ(r.polygons_triangulated, 1u);
  EXPECT_EQ(p.faces.size(), 3u);
  ASSERT_EQ(p.corner_uvs.size(), 9u);
  EXPECT_EQ(p.corner_uvs[3].x, 0.0);  // second triangle starts at the fan's first corner
  EXPECT_EQ(p.corner_uvs[4].y, 1.0);
}

namespace {
// A GLB with one tetrahedron mesh instanced twice: translated by +3 x, and mirrored in x then translated
// by -3 x (the mirror must flip the winding back to outward).
void writeTetraGlb(const std::string& path) {
  const float pos[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  const uint16_t idx[] = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  std::string bin(reinterpret_cast<const char*>(pos), sizeof pos);
  bin.append(reinterpret_cast<const char*>(idx), sizeof idx);
  std::string json =
      R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0,1]}],)"
      R"("nodes":[{"mesh":0,"translation":[3,0,0]},{"children":[2],"translation":[-3,0,0]},{"mesh":0,"scale":[-1,1,1]}],)"
      R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],)"
      R"("accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,1]},)"
      R"({"bufferView":1,"componentType":5123,"count":12,"type":"SCALAR"}],)"
      R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":24}],)"
      R"("buffers":[{"byteLength":72}]})";
  while (json.size() % 4) json += ' ';
  std::ofstream out(path, std::ios::binary);
  auto u32 = [&](uint32_t v) { out.write(reinterpret_cast<const char*>(&v), 4); };
  u32(0x46546C67);
  u32(2);
  u32(uint32_t(12 + 8 + json.size() + 8 + bin.size()));
  u32(uint32_t(json.size()));
  u32(0x4E4F534A);
  out << json;
  u32(uint32_t(bin.size()));
  u32(0x004E4942);
  out << bin;
}
}  // namespace

TEST(MeshFormats, GltfNodeTransformsAreApplied) {
  std::string path = outputFile("tetra_instances.glb");
  writeTetraGlb(path);
  Mesh m = loadOk(path);
  MeshStats s = measureMesh(m);
  EXPECT_EQ(s.vertices, 8u);
  EXPECT_EQ(s.faces, 8u);
  EXPECT_EQ(s.components, 2u);
  EXPECT_EQ(s.genus, 0);
  EXPECT_DOUBLE_EQ(s.bbox.lo.x, -4.0);
  EXPECT_DOUBLE_EQ(s.bbox.hi.x, 4.0);
  // Both instances wound outward: each contributes +1/6.
  EXPECT_NEAR(signedVolume(m), 2.0 / 6.0, 1e-12);
  expectManifold(m);
}

// ---------------------------------------------------------------------------------------------------------
// Malformed files

TEST(MeshBadInput, MalformedFilesAreRejectedWithTheirName) {
  const char* files[] = {
      "bad_index.ply",
      "bad_negative_index.ply",
      "bad_nan.ply",
      "bad_inf.ply",
      "bad_zero_face.ply",
      "bad_empty.ply",
      "bad_huge_count.ply",
      "bad_huge_count_binary.ply",
      "bad_huge_list.ply",
      "bad_truncated.ply",
      "bad_truncated_ascii.ply",
      "bad_no_end_header.ply",
      "bad_magic.ply",
      "bad_no_xyz.ply",
      "bad_index.obj",
      "bad_zero_index.obj",
      "bad_negative_index.obj",
      "bad_nan.obj",
      "bad_inf.obj",
      "bad_overflow.obj",
      "bad_truncated.obj",
      "bad_truncated_vertex.obj",
      "bad_empty.obj",
      "bad_texcoord_index.obj",
      "bad_index.off",
      "bad_negative_index.off",
      "bad_nan.off",
      "bad_truncated.off",
      "bad_truncated_face.off",
      "bad_huge_count.off",
      "bad_empty.off",
      "bad_zero_face.off",
      "bad_magic.off",
      "bad_negative_count.off",
      "bad_index.gltf",
      "bad_nan.gltf",
      "bad_accessor_count.gltf",
      "bad_index_count.gltf",
      "bad_json.gltf",
      "bad_empty.gltf",
      "bad_buffer_view.gltf",
      "bad_truncated.glb",
      "bad_magic.glb",
      "bad_inf.glb",
      "bad_node_cycle.gltf",
  };
  for (const char* name : files) {
    const std::string path = badFile(name);
    ASSERT_TRUE(std::filesystem::exists(path)) << path;
    auto m = loadMesh(path);
    ASSERT_FALSE(m) << name << " loaded";
    EXPECT_EQ(m.error().code, ErrorCode::BadInput) << name << ": " << m.error().message;
    EXPECT_EQ(m.error().message.rfind(path + ": ", 0), 0u) << m.error().message;
    EXPECT_EQ(m.error().message.find('\n'), std::string::npos) << m.error().message;
    EXPECT_GT(m.error().message.size(), path.size() + 2) << name;
  }
}

// A missing input is bad input (exit code 2), like any other unusable input file.
TEST(MeshBadInput, MissingFileIsBadInput) {
  auto m = loadMesh(badFile("does_not_exist.ply"));
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().code, ErrorCode::BadInput);
  EXPECT_NE(m.error().message.find("does_not_exist.ply"), std::string::npos);
  auto g = loadMesh(badFile("does_not_exist.glb"));
  ASSERT_FALSE(g);
  EXPECT_EQ(g.error().code, ErrorCode::BadInput);
}

TEST(MeshBadInput, UnknownExtensionIsRejected) {
  auto m = loadMesh(asset("spot_texture.png"));
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().code, ErrorCode::BadInput);
}

namespace {
// Small valid files of every format, written from one mesh; the corruption tests start from these.
// `prefix` keeps the files of tests that ctest may run at the same time apart.
std::vector<std::string> writeSmallFiles(const Mesh& m, const std::string& prefix) {
  std::vector<std::string> paths;
  for (const char* format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
    paths.push_back(outputFile(prefix + "small_" + format + ".ply"));
    writePly(paths.back(), m, format);
  }
  paths.push_back(outputFile(prefix + "small.obj"));
  {
    std::ofstream out(paths.back());
    for (Vec3 p : m.positions) out << "v " << float(p.x) << " " << float(p.y) << " " << float(p.z) << "\n";
    for (size_t i = 0; i < m.positions.size(); ++i) out << "vt 0." << i % 10 << " 0.5\n";
    for (const Face& f : m.faces)
      out << "f " << f[0] + 1 << "/" << f[0] + 1 << " " << f[1] + 1 << "/" << f[1] + 1 << " " << f[2] + 1 << "/"
          << f[2] + 1 << "\n";
  }
  paths.push_back(outputFile(prefix + "small.off"));
  {
    std::ofstream out(paths.back());
    out << "OFF\n" << m.positions.size() << " " << m.faces.size() << " 0\n";
    for (Vec3 p : m.positions) out << float(p.x) << " " << float(p.y) << " " << float(p.z) << "\n";
    for (const Face& f : m.faces) out << "3 " << f[0] << " " << f[1] << " " << f[2] << "\n";
  }
  paths.push_back(outputFile(prefix + "small.glb"));
  {
    std::string bin;
    for (Vec3 p : m.positions)
      for (float c : {float(p.x), float(p.y), float(p.z)}) bin.append(reinterpret_cast<const char*>(&c), 4);
    const size_t index_offset = bin.size();
    for (const Face& f : m.faces)
      for (uint32_t v : f) bin.append(reinterpret_cast<const char*>(&v), 4);
    std::string json = R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
                       R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],)"
                       R"("accessors":[{"bufferView":0,"componentType":5126,"count":)" +
                       std::to_string(m.positions.size()) +
                       R"(,"type":"VEC3"},{"bufferView":1,"componentType":5125,"count":)" +
                       std::to_string(m.faces.size() * 3) +
                       R"(,"type":"SCALAR"}],"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":)" +
                       std::to_string(index_offset) + R"(},{"buffer":0,"byteOffset":)" + std::to_string(index_offset) +
                       R"(,"byteLength":)" + std::to_string(bin.size() - index_offset) +
                       R"(}],"buffers":[{"byteLength":)" + std::to_string(bin.size()) + "}]}";
    while (json.size() % 4) json += ' ';
    std::ofstream out(paths.back(), std::ios::binary);
    auto u32 = [&](uint32_t v) { out.write(reinterpret_cast<const char*>(&v), 4); };
    u32(0x46546C67);
    u32(2);
    u32(uint32_t(12 + 8 + json.size() + 8 + bin.size()));
    u32(uint32_t(json.size()));
    u32(0x4E4F534A);
    out << json;
    u32(uint32_t(bin.size()));
    u32(0x004E4942);
    out << bin;
    // The same model as text glTF with the buffer as a base64 data URI.
    static constexpr char kBase64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string b64;
    for (size_t i = 0; i < bin.size(); i += 3) {
      uint32_t chunk = uint32_t(uint8_t(bin[i])) << 16;
      if (i + 1 < bin.size()) chunk |= uint32_t(uint8_t(bin[i + 1])) << 8;
      if (i + 2 < bin.size()) chunk |= uint32_t(uint8_t(bin[i + 2]));
      const size_t n = std::min<size_t>(3, bin.size() - i);  // bytes in this group: n + 1 digits, then '='
      for (size_t k = 0; k < 4; ++k) b64 += k <= n ? kBase64[(chunk >> (18 - 6 * k)) & 63] : '=';
    }
    std::string text = json;
    const std::string buffers = R"("buffers":[{)";
    text.insert(text.find(buffers) + buffers.size(), R"("uri":"data:application/octet-stream;base64,)" + b64 + R"(",)");
    paths.push_back(outputFile(prefix + "small.gltf"));
    std::ofstream gltf(paths.back());
    gltf << text;
  }
  return paths;
}

// Scratch files rewritten thousands of times go to memory where the system has it (/dev/shm): on a busy
// disk each rewrite would otherwise wait for the file system.
std::string scratchFile(const std::string& name) {
  std::error_code ec;
  if (std::filesystem::is_directory("/dev/shm", ec)) {
    std::string dir = "/dev/shm/mcgim_test_mesh_io_" + std::to_string(::getpid());
    std::filesystem::create_directories(dir, ec);
    if (!ec) return dir + "/" + name;
  }
  return outputFile(name);
}

std::vector<char> fileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<char>(std::istreambuf_iterator<char>(in), {});
}
void putBytes(const std::string& path, const std::vector<char>& bytes, size_t n) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(n));
}

// A load either fails with BadInput naming the file, or yields a clean manifold mesh.
void expectCleanOutcome(const std::string& path, const std::string& what) {
  auto m = loadMesh(path);
  if (!m) {
    EXPECT_EQ(m.error().code, ErrorCode::BadInput) << what << ": " << m.error().message;
    EXPECT_EQ(m.error().message.rfind(path + ": ", 0), 0u) << what << ": " << m.error().message;
    EXPECT_EQ(m.error().message.find('\n'), std::string::npos) << what;
    return;
  }
  for (Vec3 p : m->positions) ASSERT_TRUE(isFinite(p)) << what;
  for (const Face& f : m->faces)
    for (uint32_t v : f) ASSERT_LT(v, m->positions.size()) << what;
  ASSERT_TRUE(m->corner_uvs.empty() || m->corner_uvs.size() == 3 * m->faces.size()) << what;
  Topology t = buildTopology(*m);
  std::string why;
  EXPECT_TRUE(validateTopology(*m, t, &why)) << what << ": " << why;
}
}  // namespace

TEST(MeshBadInput, EveryTruncationOfEveryFormatFailsCleanly) {
  for (const std::string& path : writeSmallFiles(makeIcosphere(0), "truncation_")) {
    ASSERT_TRUE(loadMesh(path)) << path;
    std::vector<char> bytes = fileBytes(path);
    const std::string cut = scratchFile("cut" + std::filesystem::path(path).extension().string());
    for (size_t n = 0; n < bytes.size(); ++n) {
      putBytes(cut, bytes, n);
      expectCleanOutcome(cut, path + " cut at " + std::to_string(n));
    }
    std::error_code ec;
    std::filesystem::remove(cut, ec);
    std::filesystem::remove(std::filesystem::path(cut).parent_path(), ec);  // only if empty
  }
}

TEST(MeshBadInput, RandomByteCorruptionOfEveryFormatFailsCleanly) {
  uint64_t state = 0x9E3779B97F4A7C15ull;  // fixed seed: the same corruptions every run
  auto random = [&] {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return state;
  };
  for (const std::string& path : writeSmallFiles(makeIcosphere(0), "corruption_")) {
    std::vector<char> bytes = fileBytes(path);
    const std::string bad = scratchFile("corrupt" + std::filesystem::path(path).extension().string());
    for (int trial = 0; trial < 300; ++trial) {
      std::vector<char> copy = bytes;
      for (int k = 0; k < 1 + int(random() % 3); ++k) copy[random() % copy.size()] = char(random());
      putBytes(bad, copy, copy.size());
      expectCleanOutcome(bad, path + " trial " + std::to_string(trial));
    }
    std::error_code ec;
    std::filesystem::remove(bad, ec);
    std::filesystem::remove(std::filesystem::path(bad).parent_path(), ec);  // only if empty
  }
}

TEST(MeshCleanUp, MoebiusStripBecomesManifold) {
  // A non-orientable strip: n quads around a circle with a half twist, so one edge joins faces of equal
  // winding.
  const int n = 12;
  Mesh m;
  for (int i = 0; i < n; ++i) {
    double a = 2 * std::numbers::pi * i / n, t = a / 2;
    for (double s : {-0.3, 0.3}) {
      double w = 1 + s * std::cos(t);
      m.positions.push_back({w * std::cos(a), w * std::sin(a), s * std::sin(t)});
    }
  }
  for (int i = 0; i < n; ++i) {
    uint32_t a0 = uint32_t(2 * i), a1 = a0 + 1;
    uint32_t b0 = uint32_t(2 * ((i + 1) % n)), b1 = b0 + 1;
    if (i == n - 1) std::swap(b0, b1);  // the half twist
    m.faces.push_back({a0, b0, b1});
    m.faces.push_back({a0, b1, a1});
  }
  LoadReport r;
  Mesh c = cleanMesh(m, {}, &r);
  EXPECT_GT(r.nonmanifold_edges, 0u);
  EXPECT_EQ(c.faces.size(), m.faces.size());
  expectManifold(c);
}

TEST(MeshCleanUp, RandomTriangleSoupsBecomeManifold) {
  uint64_t state = 12345;  // fixed seed
  auto random = [&] {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return state;
  };
  for (int trial = 0; trial < 200; ++trial) {
    Mesh m;
    const uint32_t nv = 4 + uint32_t(random() % 8);
    for (uint32_t v = 0; v < nv; ++v)
      m.positions.push_back({double(random() % 1000), double(random() % 1000), double(random() % 1000)});
    const size_t nf = 1 + random() % 30;
    for (size_t f = 0; f < nf; ++f)
      m.faces.push_back({uint32_t(random() % nv), uint32_t(random() % nv), uint32_t(random() % nv)});
    LoadReport r;
    Mesh c = cleanMesh(m, {}, &r);
    SCOPED_TRACE("trial " + std::to_string(trial));
    expectManifold(c);
    EXPECT_EQ(c.faces.size() + r.degenerate_faces + r.duplicate_faces, m.faces.size());
    EXPECT_EQ(c.positions.size(), nv - r.welded_vertices - r.unreferenced_vertices + r.split_vertices);
  }
}

TEST(MeshFormats, ObjMaterialTextureIsResolvedNextToTheFile) {
  const std::string obj = outputFile("textured_quad.obj");
  {
    std::ofstream mtl(outputFile("textured_quad.mtl"));
    mtl << "newmtl skin\nKd 1 1 1\nmap_Kd skin.png\n";
    std::ofstream out(obj);
    out << "mtllib mesh_io_textured_quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
           "usemtl skin\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n";
  }
  Mesh m = loadOk(obj);
  EXPECT_EQ(std::filesystem::path(m.texture_path), std::filesystem::path(MCGIM_TEST_OUTPUT_DIR) / "skin.png");
  ASSERT_EQ(m.corner_uvs.size(), 6u);
  EXPECT_EQ(m.corner_uvs[2].x, 1.0);
  EXPECT_EQ(m.corner_uvs[2].y, 1.0);
}

TEST(MeshFormats, PlyPerFaceTexcoordsBecomeCornerUvs) {
  const std::string path = outputFile("quad_texcoord.ply");
  {
    std::ofstream out(path);
    out << "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
           "element face 1\nproperty list uchar float texcoord\nproperty list uchar int vertex_indices\nend_header\n"
           "0 0 0\n1 0 0\n1 1 0\n0 1 0\n8 0 0 0.5 0 0.5 0.5 0 0.5\n4 0 1 2 3\n";
  }
  LoadReport r;
  Mesh m = loadOk(path, &r);
  EXPECT_EQ(r.polygons_triangulated, 1u);
  ASSERT_EQ(m.corner_uvs.size(), 6u);
  EXPECT_EQ(m.corner_uvs[2].x, 0.5);  // corner 2 of the quad
  EXPECT_EQ(m.corner_uvs[5].y, 0.5);  // corner 3 of the quad
  EXPECT_EQ(m.corner_uvs[5].x, 0.0);
}

TEST(MeshCleanUp, WeldTreatsSignedZerosAsEqual) {
  Mesh m = fromArrays({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-0.0, 0, -0.0}, {0, -1, 0}}, {{0, 1, 2}, {3, 4, 1}});
  LoadReport r;
  Mesh c = cleanMesh(m, {}, &r);
  EXPECT_EQ(r.welded_vertices, 1u);
  EXPECT_EQ(measureMesh(c).components, 1u);
}

TEST(MeshFormats, OffVariantsWithCommentsColoursAndInlineCounts) {
  const std::string coff = outputFile("tetra_colour.off");
  {
    std::ofstream out(coff);
    out << "COFF 4 4 6  # counts on the magic line\n\n# vertices with RGBA\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n"
           "0 1 0 0 0 255 255\n0 0 1 9 9 9 255\n3 0 2 1 1 0 0\n3 0 1 3\n3 0 3 2 0.5 0.5 0.5\n3 1 2 3\n";
  }
  Mesh m = loadOk(coff);
  MeshStats s = measureMesh(m);
  EXPECT_EQ(s.vertices, 4u);
  EXPECT_EQ(s.faces, 4u);
  EXPECT_EQ(s.genus, 0);
  EXPECT_EQ(s.boundary_edges, 0u);
  EXPECT_NEAR(signedVolume(m), 1.0 / 6.0, 1e-12);
}

TEST(MeshCleanUp, ClosedComponentsWoundInwardAreFlipped) {
  Mesh inward = tetrahedron(1, {100, 100, 100});  // far from the origin
  for (Face& f : inward.faces) std::swap(f[1], f[2]);
  Mesh open_inward = makeHemisphere(2);
  for (Face& f : open_inward.faces) std::swap(f[1], f[2]);
  Mesh m = concatenate(concatenate(inward, tetrahedron(1, {5, 0, 0})), open_inward);
  for (size_t f = 0; f < m.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) m.corner_uvs.push_back({double(f), double(k)});
  LoadReport r;
  Mesh c = cleanMesh(m, {}, &r);
  EXPECT_EQ(r.flipped_components, 1u);
  for (size_t f = 0; f < 4; ++f) {
    EXPECT_EQ(c.faces[f][1], m.faces[f][2]);
    EXPECT_EQ(c.corner_uvs[3 * f + 1].y, 2.0);  // UVs follow their corners
  }
  for (size_t f = 4; f < c.faces.size(); ++f) EXPECT_EQ(c.faces[f], m.faces[f]);
  expectManifold(c);
}

TEST(MeshAssets, ClosedAssetsAreWoundOutward) {
  for (const char* name : {"horse.ply", "rocker-arm.off", "spot.obj", "fandisk.obj", "cow.ply"}) {
    Loaded l = load(name);
    EXPECT_GT(signedVolume(l.mesh), 0) << name;
  }
}

// FNV-1a 64 as published (test vectors), fed in pieces as a whole; the source hash of a mesh file follows its
// bytes, and a .gltf's also the bytes of the external buffers it names.
TEST(SourceHash, FollowsTheBytesOfTheFileAndOfAGltfsExternalBuffers) {
  EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(fnv1a64("bar", fnv1a64("foo")), fnv1a64("foobar"));
  EXPECT_EQ(hex64(0xaf63dc4c8601ec8cull), "af63dc4c8601ec8c");
  EXPECT_EQ(hex64(10), "000000000000000a");
  auto write = [](const std::string& path, const std::string& text) {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  };
  const std::string obj = outputFile("hash.obj"), triangle = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  write(obj, triangle);
  auto first = sourceHash(obj);
  ASSERT_TRUE(first.ok()) << first.error().message;
  EXPECT_EQ(*first, "fnv1a64:" + hex64(fnv1a64(triangle)));
  write(obj, triangle + "\n");
  EXPECT_NE(*sourceHash(obj), *first);
  write(obj, triangle);
  EXPECT_EQ(*sourceHash(obj), *first);

  const std::string gltf = outputFile("hash.gltf"), bin = outputFile("hash part.bin");
  const std::string name = std::filesystem::path(bin).filename().string();
  write(gltf, R"({"buffers":[{"uri":"data:application/octet-stream;base64,AAAA","byteLength":3},)"
              R"({"uri":"mesh_io_hash%20part.bin","byteLength":4}]})");
  ASSERT_EQ(name, "mesh_io_hash part.bin");
  write(bin, "abcd");
  auto with_buffer = sourceHash(gltf);
  ASSERT_TRUE(with_buffer.ok()) << with_buffer.error().message;
  write(bin, "abce");
  auto edited = sourceHash(gltf);
  ASSERT_TRUE(edited.ok()) << edited.error().message;
  EXPECT_NE(*edited, *with_buffer);
  std::filesystem::remove(bin);
  auto missing = sourceHash(gltf);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find(gltf), std::string::npos) << missing.error().message;

  EXPECT_TRUE(isMeshPath("a/B.PLY"));
  EXPECT_TRUE(isMeshPath("x.glb"));
  EXPECT_FALSE(isMeshPath("x.exr"));
  EXPECT_FALSE(isMeshPath("obj"));
}
