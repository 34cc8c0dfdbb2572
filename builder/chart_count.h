// The chart count for a budget (the paper's Figure 13: few charts stretch, many spend samples on gutters and
// seams, and the best count between depends on the mesh and the budget).
#pragma once

#include <string>
#include <vector>

#include "build.h"

namespace mcgim {

struct ChartCountOptions {
  std::vector<int> candidates = {5, 10, 25, 50, 100};  // counts the search may try, ascending
  int start = 25;                                      // the search starts at the candidate nearest this
  size_t samples = 100000;                             // area-uniform samples per surface of each try's geometry PSNR
};

struct ChartCountChoice {
  int charts = 0;                    // the count chosen
  std::vector<ChartCountTry> tries;  // in the order tried
  double seconds = 0;                // the whole search
};

// A hill climb over options.candidates from the one nearest `start`: each count tried is built as `options`
// builds it (its budget, seed, seed tries) but one level and without §4.6 optimization, which moves every
// count's PSNR alike, and measured against `mesh` (geometry PSNR, `samples` per surface); the climb moves to
// the better neighbour while it gains and stops at a count both of whose neighbours are no better. A count
// whose build fails counts as the worst. Deterministic for a given mesh and options. Error: every try failed
// (the error of the first).
Result<ChartCountChoice> chooseChartCount(const Mesh& mesh, const BuildOptions& options,
                                          const ChartCountOptions& count_options = {},
                                          Progress& progress = nullProgress());

}  // namespace mcgim
