// Synthetic MCGIMs from analytic parametrizations, for tests that run before (or without) the builder.
// Charts are separated by at least one undefined sample, so the §3 rule never joins two charts. Samples on
// the seam between two adjacent charts are computed from the same parameters and are bitwise equal, so
// welding identical positions (measureWatertightness) closes the sphere and the torus.
#pragma once

#include "geometry_image.h"

namespace mcgim {

// A unit sphere as 6 cube-face charts of n×n samples each (gnomonic projection of the cube faces), laid out
// 3×2 with a 1-sample gutter: (3n+2)×(2n+1) samples. Every quad of a chart is fully defined, so the
// reconstruction has exactly 6·2·(n−1)² triangles. Charts are not zippered (the unwelded sphere has cracks).
GeometryImage syntheticSphere(int n = 16);

// A torus (radii R = 1, r = 0.4) cut into `charts` bands along the big circle, each nu×nv samples, laid out
// side by side with a 1-sample gutter. The reconstruction has exactly charts·2·(nu−1)·(nv−1) triangles.
GeometryImage syntheticTorus(int nu = 16, int nv = 16, int charts = 2);

// A single chart that is a height field z = f(x, y) over n×n samples with holes: every sample with
// (x*7 + y*3) % 11 == 0 undefined, so quads with 3 defined samples appear. Exact counts follow from the rule.
GeometryImage syntheticHeightField(int n = 16);

}  // namespace mcgim
