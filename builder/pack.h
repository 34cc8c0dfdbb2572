// §4.3 Chart packing: the Tetris packing of Lévy et al. 2002 with 16 orientations per chart, into the best
// rectangle under a sample budget, at the largest chart scale (1% steps down from 100% efficiency) that fits;
// then (beyond the paper) charts grow into the free space around them (growCharts).
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "parametrize.h"

namespace mcgim {

struct PackOptions {
  size_t budget = 65536;     // upper bound on width*height
  double max_aspect = 4.0;   // max(W,H)/min(W,H) < max_aspect
  int orientations = 16;     // chart rotations tried: k * 360°/orientations
  int gutter = 1;            // undefined samples kept between charts (no 2×2 quad holds two charts)
  double scale_step = 0.01;  // relative scale decrease per attempt
  // At the scale that fits, heights below each width's tallest packing are also tried (the paper's nested
  // loops over widths and heights), keeping the smallest rectangle.
  bool refine_heights = true;
  // Charts may also drop into the gaps left under overhanging charts (a skyline with holes),
  // chosen by the same wasted-space cost with each column's gap measured down to the chart below it. In the
  // refined sweep (refine_heights), a small chart (at most half the mean size) that finds no place there or on
  // the horizon takes the lowest clear place anywhere in the rectangle rather than ending the run.
  bool use_holes = true;
  // Per-chart multipliers of the common scale (empty: all 1), for charts too coarse at the common scale to
  // sample as disks or to keep a mesh hole open (§4.4 "some discretized charts could become annuli"; build
  // enlarges them and packs again). ChartPlacement::scale is the common scale times the chart's multiplier
  // (times its growth, grow_charts).
  std::vector<double> chart_scale;
  // The common scale at which a packing of nearly the same charts fitted (a remedy's previous attempt: charts
  // enlarged or split), 0 for none. The walk then starts one step above it instead of at 100% packing
  // efficiency; when that scale fits, the walk goes up while the scales above fit too. A packing found so is
  // the walk's from the top wherever fitting is monotone in the scale, in a few attempts instead of ~16.
  double start_scale_hint = 0;
  // Coarse to fine (without a start_scale_hint): from budgets of 16,384 up, the walk runs first at budget/4^k,
  // …, budget/4 (the smallest at least 4,096; at the rectangles' tallest heights only), each from the scale
  // the coarser ones predict (the fraction of the budget filled rises as the charts' boundary waste falls,
  // ∝ 1/sqrt(budget)), and the walk at the budget starts from their prediction (start_scale_hint). The walk
  // then makes 2–3 attempts at the budget instead of ~16, the others on a quarter of the samples or fewer.
  // false: the walk from 100% efficiency at the budget.
  bool coarse_to_fine = true;
  // Beyond the paper: after the walk, charts grow into the free space around them (growCharts):
  // more samples in the same rectangle, for at most grow_stretch_loss of L2 stretch efficiency as packed.
  bool grow_charts = true;
  double grow_step = 0.0025;  // relative scale added per growth step
  int grow_window = 4;        // samples a grown chart may shift from its re-centred place, per step
  // Largest loss of stretch efficiency as packed (absolute: 0.001 = 0.1 point).
  double grow_stretch_loss = 0.0015;
};

struct ChartPlacement {
  int orientation = 0;  // rotation k * 360°/orientations of the chart's uv
  int x = 0, y = 0;     // image position of sample (0,0) of the chart's raster (see raster.h)
  double scale = 0;     // image samples per uv unit of this chart: Layout::scale × its chart_scale multiplier ×
                        // its growth (PackOptions::grow_charts)
};

struct Layout {
  int width = 0, height = 0;
  int orientations = 16;
  double scale = 0;                        // samples per uv unit common to the charts (see chart_scale)
  std::vector<ChartPlacement> placements;  // indexed like Atlas::charts
  size_t defined_samples = 0;
  double packing_efficiency = 0;  // defined_samples / (width*height)
  int scale_attempts = 0;
  int coarse_attempts = 0;  // scales packed at the coarser budgets (PackOptions::coarse_to_fine)
  double start_scale = 0;   // s0 = sqrt(budget / uv area); scale = s0·(1 − scale_step)^scale_index
  int scale_index = 0;      // scale_attempts counts the scales packed from the walk's start
  int gutter = 1;
  // Chart growth (PackOptions::grow_charts):
  size_t walk_defined_samples = 0;     // defined samples of the walk's packing, before growth
  double walk_packing_efficiency = 0;  // walk_defined_samples / (width*height)
  size_t grown_charts = 0;             // charts whose scale grew
  int grow_steps = 0;
  double stretch_efficiency = 0;  // L2 stretch efficiency as packed (every chart at its placement's scale)
};

// ErrorCode::Budget when no scale fits (the message gives the smallest budget that would).
Result<Layout> pack(const Mesh& mesh, const Charts& charts, const Atlas& atlas, const PackOptions& options = {},
                    Progress& progress = nullProgress());

// ---- The packer on abstract footprints, so it is testable without meshes. ----

// A chart's discrete shape at one orientation (§4.3: "the charts are rasterized into a buffer to obtain their
// discrete shapes"): its defined samples inside their tight bounding box.
struct Footprint {
  int width = 0, height = 0;  // the tight box; 0×0 when nothing is defined
  int x0 = 0, y0 = 0;         // mask sample (0,0) is raster sample (x0, y0)
  std::vector<uint8_t> mask;  // width*height, index y*width + x, 1 = defined
  size_t defined = 0;
};
// The footprint of a raster-sized mask (any nonzero = defined), cropped to its tight box.
Footprint makeFootprint(int width, int height, const std::vector<uint8_t>& defined);

// One packing of footprints[chart * orientations + k] (k = orientation) into a rectangle.
struct Packing {
  int width = 0, height = 0;               // the rectangle, cropped to the charts and the aspect limit
  std::vector<ChartPlacement> placements;  // scale left 0; x, y place raster sample (0,0) (Footprint::x0/y0)
  size_t defined = 0;
};

// §4.3 Tetris: charts inserted largest first (defined samples at orientation 0, ties by index), each at the
// orientation and column minimizing wasted space: the gap between the atlas horizon and the chart's lower
// horizon plus, weighted 2, the holes between the chart's lower and upper envelopes (both under the chart's
// own columns); ties go to the lower top, then the first orientation and column. Each chart is dilated by
// `gutter` against the others. nullopt when some chart does not fit in width×height; the returned
// rectangle is width×height.
std::optional<Packing> packTetris(const std::vector<Footprint>& footprints, int orientations, int width, int height,
                                  int gutter);

// §4.3 domain dimensions: the smallest rectangle with W·H <= budget and aspect < max_aspect that a Tetris packing
// fits. Every width is tried at its tallest allowed height (then, with refine_heights and once some rectangle fits,
// again with small charts placed anywhere, and at lower heights) under two placement costs (packTetris's, and one
// that also weighs the chart's top), keeping the smallest rectangle, then the squarest, then the narrowest. nullopt
// when none fits. budget = SIZE_MAX means unbounded (widths are then searched until no smaller rectangle is
// possible).
std::optional<Packing> packBestRectangle(const std::vector<Footprint>& footprints, const PackOptions& options);

// Footprint of chart `chart` at a scale and orientation; must be a pure function, callable from two threads.
using FootprintFn = std::function<Footprint(size_t chart, double scale, int orientation)>;

// The §4.3 scale walk over any rasterizer on the grid s0·(1 − scale_step)^i, s0 = sqrt(budget / uv_area):
// from the first scale whose orientation-0 footprints hold at most `budget` samples (100% efficiency),
// every scale in turn until a packing fits. Errors: BadInput for no charts or a non-positive area;
// Budget when no scale fits, naming the smallest budget found to fit.
Result<Layout> packFootprints(size_t chart_count, double uv_area, const FootprintFn& footprint,
                              const PackOptions& options = {}, Progress& progress = nullProgress());

// ---- Chart growth. ----

// What the L2 stretch efficiency of an atlas needs per chart: its surface area, uv area (final, relatively
// scaled) and L2 stretch (ChartParam::l2_stretch, domain scaled to the chart's surface area).
struct ChartStretch {
  double surface_area = 0, uv_area = 0, l2 = 0;
};
std::vector<ChartStretch> chartStretch(const Atlas& atlas);
// The L2 stretch efficiency (1 / L2², domain scaled to the surface area) of the atlas with chart c's uv scaled by
// multipliers[c] (all 1: the atlas's own): chart c contributes W_c = A_c²·L2_c²/U_c to Σ A·L2², which scales by 1/m²
// while its uv area U_c scales by m², so efficiency = (Σ A_c)² / (Σ W_c/m_c² · Σ U_c·m_c²). Uniform multipliers leave
// it unchanged.
double stretchEfficiency(const std::vector<ChartStretch>& charts, const std::vector<double>& multipliers);

// Grows the charts of a layout into the free space around them (beyond the paper, after §4.3's walk): the
// chart with the smallest scale relative to Layout::scale (ties: more samples, then the lower index) takes
// grow_step more scale when its footprint at that scale, placed so its centroid stays put and shifted by at
// most grow_window samples (nearest shift first, then row by row), lies inside the rectangle and `gutter`
// samples clear of every other chart, and the stretch efficiency as packed stays within grow_stretch_loss of
// the layout's before growth; otherwise that chart grows no further. The rectangle, orientations and the other
// charts do not change, so defined samples only increase. `footprint(c, s, k)` rasterizes chart c at absolute
// scale s (no chart_scale applied); `stretch` is indexed like the placements. Updates placements, defined_samples,
// packing_efficiency, walk_defined_samples, walk_packing_efficiency, grown_charts, grow_steps and stretch_efficiency
// (only the figures when options.grow_charts is false). Deterministic.
void growCharts(Layout& layout, const FootprintFn& footprint, const std::vector<ChartStretch>& stretch,
                const PackOptions& options);

// Per image sample: the chart whose packed footprint covers it, or kNoPackedChart.
constexpr uint32_t kNoPackedChart = 0xFFFFFFFFu;
std::vector<uint32_t> layoutChartMap(const Layout& layout, const std::vector<Footprint>& placed_footprints);
// The footprints of a layout's charts at their placed orientation and scale (rasterizeChart).
std::vector<Footprint> layoutFootprints(const Mesh& mesh, const Charts& charts, const Atlas& atlas,
                                        const Layout& layout);

}  // namespace mcgim
