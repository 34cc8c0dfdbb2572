// §4.2 Chart parametrization: each chart flattened with minimal L2 geometric stretch (Sander et al. 2001),
// boundary free, injective; charts scaled relative to each other by their stretch (Sander et al. 2002).
#pragma once

#include <vector>

#include "chartify.h"

namespace mcgim {

struct ParametrizeOptions {
  int max_iterations = 100;   // stretch-optimization sweeps per hierarchy level
  double tolerance = 1e-6;    // relative stretch decrease at which a level stops
  bool relative_scaling = true;  // scale charts by sqrt(L2) (Sander et al. 2002)
};

struct ChartParam {
  std::vector<uint32_t> vertices;  // mesh vertex id of each local vertex
  std::vector<Face> faces;         // local vertex indices; the i-th entry is mesh face Chart::faces[i]
  std::vector<Vec2> uv;            // per local vertex; counter-clockwise where the surface is
  double l2_stretch = 0;           // area-weighted RMS of per-triangle L2 stretch, domain scaled to the chart's surface area
  double linf_stretch = 0;         // max per-triangle L∞ stretch (same scaling)
  double uv_area = 0;              // area in the final (relatively scaled) uv
  double surface_area = 0;
  bool repaired = false;
};

// All charts' uv share one unit: a uv length of 1 is about one surface length unit, up to the relative scale.
struct Atlas {
  std::vector<ChartParam> charts;  // indexed like Charts::charts
  double stretch_efficiency = 0;   // 1 / L2², L2 over the whole atlas after scaling the domain to the surface area
  size_t flipped_triangles = 0;
  size_t boundary_overlaps = 0;
  size_t repairs = 0;
};

Atlas parametrize(const Mesh& mesh, const Charts& charts, const ParametrizeOptions& options = {},
                  Progress& progress = nullProgress());

struct StretchMetrics {
  double l2 = 0, linf = 0, efficiency = 0;
  size_t flipped = 0;
};
// L2 / L∞ stretch of a set of triangles with uv, the uv domain scaled to the surface's total area.
StretchMetrics measureStretch(const std::vector<Vec3>& positions, const std::vector<Vec2>& uv,
                              const std::vector<Face>& faces);

}  // namespace mcgim
