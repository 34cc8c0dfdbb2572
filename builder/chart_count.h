// The chart count for a budget (the paper's Figure 13: few charts stretch, many spend samples on gutters and
// seams, and the best count between depends on the mesh and the budget).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "build.h"

namespace mcgim {

struct ChartCountOptions {
  std::vector<int> candidates = {5, 10, 25, 50, 100};  // counts the search may try, ascending
  int start = 25;                                      // the search starts at the candidate nearest this
  // Area-uniform samples per surface of each count's geometry PSNR (fewer rank counts a few tenths of a dB apart
  // by noise: 100,000 put the bunny's 25 charts 0.5 dB above their 1M-sample figure, and above 50's).
  size_t samples = 1000000;
};

struct ChartCountChoice {
  int charts = 0;                    // the count chosen
  std::vector<ChartCountTry> tries;  // in the order tried
  double seconds = 0;                // the whole search
};

// A hill climb over options.candidates from the one nearest `start`: `attempt(count)` builds and measures a count
// (a failed build counts as the worst); the climb moves to the better neighbour while it gains and stops at a
// count neither of whose neighbours is better, which is then the best of every count tried. Each count is
// attempted at most once. Error: every count tried failed (the first failure's message, as BadInput).
Result<ChartCountChoice> climbChartCount(const ChartCountOptions& options,
                                         const std::function<ChartCountTry(int charts)>& attempt);

// BuildOptions::auto_charts: build() and buildLevels() run climbChartCount, each attempt level 0 at the count
// (the whole pipeline, §4.6 included) measured by the geometry PSNR of its SourceError at
// ChartCountOptions::samples (the chosen level 0 keeps that error), and keep the chosen count's level 0.

}  // namespace mcgim
