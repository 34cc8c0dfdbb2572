// §4.6 Geometry image optimization (Hoppe et al. 1993): refit the samples to a dense point set of the
// reference surface plus an L^p dihedral-angle smoothness term; unified samples move as one variable.
#pragma once

#include <vector>

#include "zipper.h"

namespace mcgim {

struct OptimizeOptions {
  int outer_iterations = 8;     // closest-point projections recomputed this many times
  int inner_iterations = 30;    // solver iterations per projection
  double points_per_sample = 10;  // reference points per defined sample (at least 10)
  int p = 4;                    // L^p norm of the dihedral angles
  double smoothness = 1e-3;     // weight of the smoothness term, relative (scale-free)
  uint64_t seed = 1;
};

struct OptimizeReport {
  std::vector<double> energy;  // after each outer iteration (first entry: before)
  size_t variables = 0, points = 0;
};

ZipperedImage optimize(const Mesh& reference, const ZipperedImage& image, const OptimizeOptions& options = {},
                       OptimizeReport* report = nullptr, Progress& progress = nullProgress());

}  // namespace mcgim
