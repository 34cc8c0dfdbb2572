// §3 MCGIM reconstruction on the CPU: the reference the GPU expansion (shaders/expand.comp) matches bit for bit.
//
// Quad (x, y), 0 <= x < W-1, 0 <= y < H-1, uses a = (x,y), b = (x+1,y), c = (x+1,y+1), d = (x,y+1).
//  - fewer than 3 defined: no triangle;
//  - 3 defined: one triangle, the defined corners in the cyclic order a, b, c, d;
//  - 4 defined: two triangles split on the shorter 3D diagonal: if |a−c|² <= |b−d|² (float arithmetic,
//    each squared length summed as ((dx*dx + dy*dy) + dz*dz), no fused multiply-add) then (a,b,c), (a,c,d);
//    else (a,b,d), (b,c,d). The tie goes to the a–c diagonal.
// Triangles come out quad by quad in row-major order, the first triangle of a quad before the second.
// With uv mapped to the image without reflection, a, b, c is counter-clockwise: outward for outward charts.
// Normals (§3): normalize(cross(P(x+1,y) − P(x−1,y), P(x,y+1) − P(x,y−1))) in float, with an undefined or
// out-of-range neighbour replaced by the sample itself; zero where undefined or degenerate.
// In float: u = P(x+1,y) − P(x−1,y), v = P(x,y+1) − P(x,y−1), n = (u.y*v.z − u.z*v.y, u.z*v.x − u.x*v.z,
// u.x*v.y − u.y*v.x), len = sqrt((n.x*n.x + n.y*n.y) + n.z*n.z), normal = n / len per component; zero when
// len is 0 or not finite.
#pragma once

#include <vector>

#include "geometry_image.h"
#include "mesh.h"

namespace mcgim {

// The triangles of quad (x, y) as sample indices; returns how many (0, 1 or 2).
int quadTriangles(const GeometryImage& image, int x, int y, std::array<Face, 2>& out);
// Whether two corners of the triangle hold the same position (samples unified by §4.5): a line, never drawn.
bool degenerateTriangle(const GeometryImage& image, const Face& triangle);
Float3 sampleNormal(const GeometryImage& image, int x, int y);

struct Reconstruction {
  std::vector<Face> triangles;  // sample indices (vertex i = sample i), in the order above
  std::vector<Float3> normals;  // per sample
};
Reconstruction reconstruct(const GeometryImage& image);

// The reconstruction as a Mesh: one vertex per defined sample (weld = false) or per distinct position
// (weld = true, which also drops degenerate and duplicate triangles, as the watertightness test does).
// `vertex_sample`, when given, receives the sample index of each vertex (the first one when welded).
Mesh reconstructionMesh(const GeometryImage& image, bool weld, std::vector<uint32_t>* vertex_sample = nullptr);
// The §3 normal of each vertex's sample (vertex_sample as reconstructionMesh returns it): the approximation's
// normals for the normal PSNR (`mcgim compare`, tests).
std::vector<Vec3> vertexSampleNormals(const GeometryImage& image, const std::vector<uint32_t>& vertex_sample);

struct ReconstructionStats {
  size_t samples = 0;  // width*height
  size_t defined_samples = 0;
  size_t unique_vertices = 0;  // distinct positions among defined samples
  size_t triangles = 0;
  size_t degenerate_triangles = 0;  // two or more corners at the same position
  double packing_efficiency = 0;    // defined / (width*height)
};
ReconstructionStats measureReconstruction(const GeometryImage& image);

// The acceptance test of zippering: weld identical positions, drop degenerate and duplicate
// triangles, then every edge has two faces (one on a mesh boundary), every vertex one fan, and the
// components, genus and boundary loops equal the reference's (its boundary loops less the image's closedHoles:
// the reference is the source mesh). "Degenerate" means a repeated welded vertex
// (unified samples, §4.5); triangles of zero area with three distinct positions are kept. Samples no
// triangle uses are ignored.
struct Watertightness {
  bool watertight = false;  // manifold and matches the reference topology
  size_t nonmanifold_edges = 0, nonmanifold_vertices = 0;
  size_t boundary_edges = 0;
  MeshStats stats;     // of the welded reconstruction
  std::string reason;  // empty when watertight
};
Watertightness measureWatertightness(const GeometryImage& image, const MeshStats& reference);

}  // namespace mcgim
