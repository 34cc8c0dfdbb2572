// §4.3 Chart packing: the Tetris packing of Lévy et al. 2002 with 16 orientations per chart, into the best
// rectangle under a sample budget, at the largest chart scale (1% steps down from 100% efficiency) that fits.
#pragma once

#include <vector>

#include "parametrize.h"

namespace mcgim {

struct PackOptions {
  size_t budget = 65536;      // upper bound on width*height
  double max_aspect = 4.0;    // max(W,H)/min(W,H) < max_aspect
  int orientations = 16;      // chart rotations tried: k * 360°/orientations
  int gutter = 1;             // undefined samples kept between charts (no 2×2 quad holds two charts)
  double scale_step = 0.01;   // relative scale decrease per attempt
};

struct ChartPlacement {
  int orientation = 0;  // rotation k * 360°/orientations of the chart's uv
  int x = 0, y = 0;     // image position of sample (0,0) of the chart's raster (see sample.h)
  double scale = 0;     // image samples per uv unit
};

struct Layout {
  int width = 0, height = 0;
  int orientations = 16;
  double scale = 0;                        // samples per uv unit, common to all charts
  std::vector<ChartPlacement> placements;  // indexed like Atlas::charts
  size_t defined_samples = 0;
  double packing_efficiency = 0;           // defined_samples / (width*height)
  int scale_attempts = 0;
};

// ErrorCode::Budget when no scale fits (the message gives the smallest budget that would).
Result<Layout> pack(const Mesh& mesh, const Charts& charts, const Atlas& atlas, const PackOptions& options = {},
                    Progress& progress = nullProgress());

}  // namespace mcgim
