// Procedural test meshes of known topology. Every mesh is manifold, welded, free of degenerate faces and
// wound counter-clockwise seen from outside (open surfaces: seen from the side their normal points to).
// Invalid sizes are clamped to the smallest valid ones. Deterministic; `source` names the generator.
#pragma once

#include "mesh.h"

namespace mcgim {

// Unit sphere centred at the origin: an icosahedron split 4-to-1 `subdivisions` times, vertices projected
// onto the sphere. 10·4^s + 2 vertices, 20·4^s faces; closed, genus 0.
Mesh makeIcosphere(int subdivisions);

// Torus around the z axis: tube centre radius R, tube radius r (0 < r < R), nu segments along the big circle
// and nv around the tube (each at least 3). nu·nv vertices, 2·nu·nv faces; closed, genus 1.
Mesh makeTorus(double R, double r, int nu, int nv);

// Closed genus-3 surface: the boundary of a slab of 7×3 unit cells, one cell thick, with the cells (1,1),
// (3,1) and (5,1) removed (three square holes in a row), every unit square split into resolution² quads
// (resolution >= 1), each quad into two triangles. Spans [0,7]×[0,3]×[0,1].
Mesh makeGenus3(int resolution);

// Planar open square [0,1]² at z = 0, normal +z: (nx+1)(ny+1) vertices, 2·nx·ny faces, one boundary loop of
// 2(nx+ny) edges; genus 0.
Mesh makeGrid(int nx, int ny);

// Upper half (z >= 0) of the unit sphere, open at the equator, normals outward: a hexagonal disk with
// `resolution` rings (ring i has 6i vertices) mapped to the sphere by polar angle. 3·res·(res+1) + 1
// vertices, 6·res² faces, one boundary loop of 6·res edges.
Mesh makeHemisphere(int resolution);

// Open patch of the cylinder of radius `radius` around the z axis, z in [0, height], azimuth in
// [0, angle] (radians), nu segments around and nv along z, normals outward. angle < 2π gives a disk
// (one boundary loop); angle >= 2π closes it into a tube (two boundary loops, genus 0).
Mesh makeCylinderPatch(double radius, double height, double angle, int nu, int nv);

// 1-to-4 midpoint subdivision: every edge split at its midpoint, every face into four (corner faces first,
// then the middle one), so the surface and its topology are unchanged and faces grow ×4. Corner UVs are
// not carried. For benchmarks of growing size (the horse: 97K → 388K → 1.55M faces).
Mesh subdivideMidpoint(const Mesh& mesh);

// ---- Stress meshes: inputs the builder must either turn into a watertight MCGIM or refuse. ----

// `count` disjoint regular tetrahedra of edge length `edge` (clamped to (0, 0.5]), centred on the points
// (i mod n, (i / n) mod n, i / n²) of the unit cubic lattice, n = ceil(cbrt(count)): 4·count vertices,
// 4·count faces, `count` closed components of genus 0.
Mesh makeTetrahedra(int count, double edge);

// Closed double cone of needles: `n` (>= 3) rim vertices on the unit circle at z = 0 and two apexes at
// z = ±height (height > 0), each apex the centre of a fan of n triangles with apex angle 2π/n. n + 2 vertices,
// 2n faces; genus 0. Large n and small height make every face a needle.
Mesh makeNeedleBicone(int n, double height);

}  // namespace mcgim
