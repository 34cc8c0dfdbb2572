// Surface distance metrics (DEVELOPERS.md definitions): geometry PSNR = 20·log10(diag_ref / d), d the larger
// of the two one-sided RMS surface distances, each from area-uniform samples with exact closest points;
// normal PSNR = 20·log10(2 / RMS‖n_ref − n_approx‖), normals interpolated at the closest points.
#pragma once

#include <vector>

#include "mesh.h"

namespace mcgim {

struct CompareOptions {
  size_t samples = 1000000;  // area-uniform samples on each surface (at least 1M for reported figures)
  uint64_t seed = 1;
};

struct DistanceReport {
  double diagonal = 0;                 // of the reference's bounding box
  double rms_ref_to_approx = 0, rms_approx_to_ref = 0;
  double max_ref_to_approx = 0, max_approx_to_ref = 0;  // one-sided Hausdorff
  double normal_rms_ref_to_approx = 0, normal_rms_approx_to_ref = 0;
  double geometry_psnr = 0;            // +inf when d = 0
  double normal_psnr = 0;              // +inf when the normals agree exactly
  size_t samples = 0;
};

// `*_normals` are per-vertex normals interpolated barycentrically (empty: vertexNormals(mesh)).
DistanceReport compareSurfaces(const Mesh& reference, const std::vector<Vec3>& reference_normals,
                               const Mesh& approx, const std::vector<Vec3>& approx_normals,
                               const CompareOptions& options = {});

}  // namespace mcgim
