// Internals shared by the files of §4.3 chart packing (pack.cpp, pack_tetris.cpp, pack_rectangle.cpp,
// pack_walk.cpp, pack_grow.cpp, pack_layout.cpp); pack.h is the stage's API.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <optional>
#include <thread>
#include <vector>

#include "pack.h"
#include "raster.h"

namespace mcgim::detail {

// Lower envelope of a dilated column with no sample: never the column that lifts a chart.
constexpr int kEmptyColumn = 1 << 29;
// Heights below this run the placement search in 16-bit lanes.
constexpr int kShortLimit = 16000;

// ---- pack_tetris.cpp: footprints prepared for the packer, one Tetris run. ----

// A footprint prepared for the packer: dilated by the gutter and profiled per dilated column.
struct Shape {
  int w = 0, h = 0;          // raw box
  int dw = 0, dh = 0;        // dilated box: raw box + 2g per axis; raw (0,0) sits at dilated (g,g)
  std::vector<int> bottom;   // per dilated column: lowest dilated row, kEmptyColumn when none
  std::vector<int> raw_top;  // per dilated column: 1 + highest raw row (dilated rows), -1 when none
  std::vector<int> raw_low;  // per dilated column: lowest raw row (dilated rows), -1 when none
  std::vector<int> top;      // per dilated column: 1 + highest dilated row, -1 when none
  std::vector<int> empty;    // dilated columns g..g+w−1 (the raw box) without a raw sample
  long long bottom_sum = 0;  // over the raw box's nonempty columns
  int nonempty = 0;
  long long holes = 0;  // in those columns: undefined dilated samples between the lower and upper envelopes
  size_t ur_area = 0;   // |raw ⊕ [0,g]²|: disjoint between charts, inside (W+g)×(H+g)
  size_t defined = 0;
  int x0 = 0, y0 = 0;
  std::vector<int16_t> bottom16;  // bottom with kEmptyColumn as kShortLimit, when every row fits 16 bits
  std::vector<int> probes;        // a few columns that bound the lift from below (see placeChart)
  std::vector<int> by_height;     // the nonempty dilated columns, tallest (top − bottom) first, ties by column
  template <class T>
  const T* bottomAs() const {
    if constexpr (sizeof(T) == 2)
      return bottom16.data();
    else
      return bottom.data();
  }
};

// All charts' shapes at one scale, shapes[chart * orientations + k], with the insertion order.
struct ShapeSet {
  std::vector<Shape> shapes;
  int orientations = 1;
  int gutter = 1;
  size_t charts = 0;
  std::vector<uint32_t> order;        // largest first
  std::vector<size_t> min_ur;         // per chart: min over orientations of ur_area
  std::vector<size_t> remaining_ur;   // per insertion step i: sum of min_ur over order[i..]
  int min_width = 0, min_height = 0;  // no rectangle narrower/lower holds every chart in some orientation
  int max_dh = 0;
  std::vector<uint8_t> empty_chart;  // no defined sample in any orientation: placed at (0,0), unpacked
  // At most half the mean chart size (orientation 0): such a chart, with no place on the horizon or in a region,
  // may still go anywhere (placeAnywhere). Larger ones end the run: they rarely find a place that way, and
  // searching for it costs more than the rest of the run.
  std::vector<uint8_t> small_chart;
};

// The footprints (footprints[chart * orientations + k]) prepared for the packer, in parallel.
ShapeSet prepareShapes(const std::vector<Footprint>& footprints, int orientations, int gutter);

struct RunResult {
  bool fits = false;
  int used_w = 0, used_h = 0;  // extent of the defined samples in the image
  std::vector<ChartPlacement> placements;
  size_t defined = 0;
  // Why a run that does not fit stopped: its extent passed area_cap, or a small chart found no place (one that
  // placeAnywhere may still place). Neither: the same run with Heuristic::anywhere stops at the same chart.
  bool capped = false;
  bool small_chart_unplaced = false;
};

// Weights of the placement cost: waste = gap + holes·holes_weight + top·top_weight (§4.3 is 1, 0).
struct Heuristic {
  int holes_weight = 1;
  int top_weight = 0;
  bool use_holes = false;  // also place charts into the gaps under overhangs (see placeInHoles)
  bool anywhere = false;   // with use_holes: a small chart with no place goes anywhere clear (placeAnywhere)
};

// Placement costs tried for every rectangle, keeping the best packing. {2, 0} weighs the holes inside a
// chart's envelopes double (a rotation that avoids them is preferred more strongly than in §4.3), {1, 4}
// adds the chart's top, so low placements win among equally wasteful ones. Chosen on the horse at 16K, 64K
// and 256K and on spot and fandisk at 64K: each alone misses the other's best scale on some of them.
inline constexpr Heuristic kPortfolio[] = {{2, 0, true}, {1, 4, true}};

// One Tetris run into width×height. Gives up (fits = false) when a chart has no place, when the charts
// left cannot fit in the space above the horizon, or when the used extent's area exceeds area_cap.
RunResult runTetris(const ShapeSet& set, int width, int height, size_t area_cap, Heuristic heur);

// ---- pack_rectangle.cpp: §4.3 domain dimensions. ----

// W·H of a packing.
size_t area(const Packing& p);
// §4.3 domain dimensions over prepared shapes. Widths are tried at their tallest allowed height; a width
// whose smallest possible rectangle is larger than the best found so far cannot win and is skipped (a
// strict test, so the result does not depend on the order the threads finish in).
// settled (optional, bounded budgets only): per width from set.min_width on and per kPortfolio entry, 1 where
// the run at the tallest height stopped for good (RunResult: neither capped nor small_chart_unplaced). The
// sweep without `refine` fills it; the refined sweep over the same set skips those runs, which would stop
// the same way. The same result with or without it.
std::optional<Packing> sweepRectangles(const ShapeSet& set, const PackOptions& o, bool refine,
                                       std::vector<uint8_t>* settled = nullptr);

// ---- pack.cpp ----

// BadUsage naming the first option out of its range; ok otherwise.
Status checkOptions(const PackOptions& o);
// A chart's footprint (§4.3: its defined samples, as §4.4 rasterizes them) at a scale and orientation.
Footprint rasterFootprint(const Mesh& mesh, const Chart& chart, const ChartParam& param, const UvEdges& edges,
                          double scale, int k, int K);

}  // namespace mcgim::detail
