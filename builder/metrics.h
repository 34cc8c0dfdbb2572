// Surface distance metrics. Geometry PSNR = 20·log10(diag_ref / d), d the larger of the two one-sided RMS
// surface distances, each from area-uniform samples with exact closest points. Normal PSNR = 20·log10(2 /
// RMS‖n_ref − n_approx‖) in two forms:
// - normal_psnr, the figure of the MCGIM paper's Table 1 (Hoppe's MeshDistance): each mesh's own
//   angle-weighted vertex normals (angleWeightedNormals; an MCGIM's reconstruction is a mesh with a vertex per
//   defined sample) interpolated linearly, not renormalized, at each sample and at its closest point; the RMS
//   over the samples of both directions together;
// - shading_normal_psnr: the normals a renderer shades with (given per vertex, e.g. an MCGIM's §3 normals;
//   else the angle-weighted ones) interpolated and renormalized; the worse of the two directions, like the
//   geometry PSNR.
// Both read the approximation's normals oriented per connected component to agree with the reference.
#pragma once

#include <vector>

#include "mesh.h"

namespace mcgim {

struct CompareOptions {
  size_t samples = 1000000;  // area-uniform samples on each surface (at least 1M for reported figures)
  uint64_t seed = 1;
};

struct DistanceReport {
  double diagonal = 0;  // of the reference's bounding box
  double rms_ref_to_approx = 0, rms_approx_to_ref = 0;
  double max_ref_to_approx = 0, max_approx_to_ref = 0;                                // one-sided Hausdorff
  double normal_rms_ref_to_approx = 0, normal_rms_approx_to_ref = 0;                  // angle-weighted, linear
  double shading_normal_rms_ref_to_approx = 0, shading_normal_rms_approx_to_ref = 0;  // renormalized
  double geometry_psnr = 0;                                                           // +inf when d = 0
  double normal_psnr = 0;          // the paper's (MeshDistance); +inf when the normals agree exactly
  double shading_normal_psnr = 0;  // renormalized normals, the worse direction
  size_t samples = 0;
  // Connected components of the approximation (faces sharing a vertex or a vertex position), and those whose
  // normals were negated for both normal figures because, summed over the samples of both directions that
  // fall on them, they point against the reference's (dot product of the angle-weighted normals below 0).
  size_t components = 0, flipped_components = 0;
};

// The per-vertex `normals` of face f interpolated at (1 − u − v, u, v) and normalized; zero where they cancel.
// The normal of a closest point, as the metrics, §4.6 optimization and texture transfer read it.
Vec3 interpolateNormal(const std::vector<Vec3>& normals, const Face& f, double u, double v);

// The per-vertex `normals` of face f interpolated at (1 − u − v, u, v), not normalized.
Vec3 interpolateNormalLinear(const std::vector<Vec3>& normals, const Face& f, double u, double v);

// `*_normals` are the per-vertex shading normals; empty (or of the wrong size): angleWeightedNormals(mesh).
// A renormalized zero normal stays zero. When either
// surface has no area (or samples == 0) every figure is NaN and samples is 0. Uses all hardware threads; the
// result depends only on the inputs and options, not on the thread count.
DistanceReport compareSurfaces(const Mesh& reference, const std::vector<Vec3>& reference_normals, const Mesh& approx,
                               const std::vector<Vec3>& approx_normals, const CompareOptions& options = {});

// Area-uniform points on a mesh (shared by the metrics and §4.6 optimization).
struct SurfacePoint {
  uint32_t face = 0;
  double u = 0, v = 0;  // point = (1 - u - v)·a + u·b + v·c of the face (a, b, c)
};
struct AreaTable {
  std::vector<double> cumulative;  // per face: total area of faces [0, f]
  double area = 0;
  uint32_t last_positive = 0;  // the last face of positive area
};
AreaTable areaTable(const Mesh& mesh);
// `count` points, faces picked by cumulative area and barycentrics by the square-root rule (uniform on the
// triangle); returned in face order. A pure function of (mesh, count, seed); empty when the area is 0.
std::vector<SurfacePoint> sampleSurface(const Mesh& mesh, const AreaTable& table, size_t count, uint64_t seed);
Vec3 surfacePosition(const Mesh& mesh, const SurfacePoint& p);
// A well-mixed seed for the random stream `stream` of `seed` (splitmix64).
uint64_t mixSeed(uint64_t seed, uint64_t stream);

}  // namespace mcgim
