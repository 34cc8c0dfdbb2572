// §4.6 Geometry image optimization (Hoppe et al. 1993): refit the samples to a dense point set of the
// reference surface plus an L^p dihedral-angle smoothness term; unified samples move as one variable.
#pragma once

#include <vector>

#include "zipper.h"

namespace mcgim {

struct OptimizeOptions {
  // Re-projecting often pays more than solving each frozen problem far: many outer iterations of few inner ones.
  int outer_iterations = 16;      // closest-point projections recomputed this many times
  int inner_iterations = 4;       // solver iterations per projection
  double points_per_sample = 10;  // reference points per defined sample (at least 10)
  int p = 4;                      // L^p norm of the dihedral angles
  double smoothness = 1e-3;       // weight of the smoothness term, relative (scale-free)
  // Weight of the reverse term Σ_j d²(x_j, reference) over the variables, in reference points: each
  // variable counts as this many reference points. It pulls folds and flaps the reference points never
  // reach back onto the surface (the metrics measure both directions). 0: Hoppe's one-sided energy.
  double reverse_weight = 1;
  uint64_t seed = 1;
  // Before each outer iteration's solve, the variables of folded triangles (normal opposite the reference's)
  // move to the reference point nearest their neighbours' mean; the step is kept only if the energy falls.
  bool repair_folds = true;
  // Orientation term (beyond the paper): weight (0 turns it off) and margin of the penalty on §3 sample
  // normals that turn against the reference (see the energy below).
  double orientation_weight = 1;
  double orientation_margin = 0.3;
  // Alignment term (beyond the paper; see optimize.cpp): weight of the §3 sample normals' deviation from the
  // reference normals, per sample like the orientation term, away from creases. 0 turns it off.
  double alignment_weight = 0.003;
  // §4.6 "smooth and regularize the sample positions across the zippered chart boundaries", before the fit:
  // each of `regularize_iterations` Jacobi steps moves every free variable with a sample fewer than
  // `regularize_band` grid steps from its chart's boundary `regularize_step` of the way to the mean, over its
  // samples, of their in-chart 4-neighbours' mean, then to the closest reference point. Zippering snaps the
  // boundary samples onto the cut-paths, so the boundary quads are squeezed or stretched across the boundary;
  // the fit cannot see it (sliding along the surface costs it nothing), a texture whose texels follow the grid
  // (texture.h) can. Seam variables between two charts slide along their seam, so creases along cut-paths stay
  // sharp. 0 (the default) turns it off: the fit alone is more accurate (figures in the README).
  int regularize_iterations = 0;
  int regularize_band = 2;
  double regularize_step = 0.5;
};

struct OptimizeReport {
  // After each outer iteration (first entry: before the fit, after any regularization); never increases.
  std::vector<double> energy;
  // The terms of each energy entry (squared length units); `orientation` holds the orientation and alignment terms.
  std::vector<double> fit, smoothness, orientation;
  size_t variables = 0, points = 0;
  size_t regularized = 0;  // variables the boundary regularization moved (0 when off)
};

// Energy (§4.6): Σ_i d²(p_i, M) + reverse_weight·Σ_j d²(x_j, reference) + μ·Σ_e θ_e^p + κ·Σ_s h_s² (the
// report's `fit` holds the first two, `orientation` the last), with p_i the reference vertices plus
// points_per_sample·(defined samples) area-uniform points, M the §3 reconstruction (shorter diagonals of the
// current positions, clusters welded, collapsed triangles dropped), θ_e the dihedral angle of each interior
// edge, and μ = smoothness · (mean squared edge length) · (points / edges), which makes the term scale-free.
// h_s = min(0, ((x_r − x_l) × (x_u − x_d))·n_s / A − orientation_margin) for each defined sample s with its §3
// central-difference neighbours (reconstruct.h), n_s the reference's interpolated normal at the closest point
// of s's input position (fixed, so the term is one smooth function of x), A the mean squared edge length,
// κ = orientation_weight·A·(points per defined sample): zippering snaps boundary samples past their interior
// neighbours where a boundary runs diagonally to the grid, which flips their normals while every triangle
// keeps its orientation. Stencils whose difference is a variable minus itself are left out (their normal is
// zero wherever they move).
// One variable per cluster (ZipperedImage::cluster; identity when empty), so unified samples stay
// bit-identical; clusters with an on_mesh_boundary sample stay fixed. Deterministic for a given seed.
// An image with no defined samples or a reference without area comes back unchanged.
ZipperedImage optimize(const Mesh& reference, const ZipperedImage& image, const OptimizeOptions& options = {},
                       OptimizeReport* report = nullptr, Progress& progress = nullProgress());

// Signed dihedral angle at edge a→b between the triangles (a, b, c) and (b, a, d): 0 when flat, positive
// when convex seen from the side the normals point to. `gradient` receives ∂θ/∂a, ∂θ/∂b, ∂θ/∂c, ∂θ/∂d
// (zero when a triangle is degenerate relative to the edge length).
double dihedralAngle(Vec3 a, Vec3 b, Vec3 c, Vec3 d, std::array<Vec3, 4>* gradient = nullptr);

}  // namespace mcgim
