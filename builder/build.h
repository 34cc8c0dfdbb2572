// The whole builder pipeline (§4), top to bottom: chartify → parametrize → pack → sample → zipper → optimize.
#pragma once

#include <string>
#include <vector>

#include "optimize.h"
#include "reconstruct.h"

namespace mcgim {

struct BuildOptions {
  ChartifyOptions chartify;
  ParametrizeOptions parametrize;
  PackOptions pack;
  SampleOptions sample;
  ZipperOptions zipper;
  OptimizeOptions optimize;
  bool optimize_enabled = true;
  // After a Budget error, build searches for the smallest budget that works (bisection over whole pack →
  // sample → zipper runs) for at most this long, then reports what it found; 0 reports the error as it came.
  double budget_search_seconds = 20;
};

struct StageTime {
  std::string stage;
  double seconds = 0;
};

// Every stage's figures, shared by the CLI, tests, benchmarks and the viewer.
struct BuildReport {
  std::vector<StageTime> times;
  ChartifyMetrics chartify;
  double stretch_efficiency = 0;
  size_t flipped_triangles = 0, param_repairs = 0;
  int width = 0, height = 0;
  double packing_efficiency = 0;
  ReconstructionStats reconstruction;
  size_t cut_node_samples = 0, unified_samples = 0;
  // Charts given a larger scale than the common one (too coarse to sample as disks or to keep a hole open,
  // §4.4), and the largest of their multipliers (1 when none).
  size_t enlarged_charts = 0;
  double largest_chart_scale = 1;
  size_t split_charts = 0;          // charts added by splitting charts sampled across a uv gap (chartify's count includes them)
  size_t reused_maps = 0;           // chart maps a split round took from the earlier rounds (ParamCache) instead of flattening
  bool far_moves_accepted = false;  // samples still moved far after the splits (ZipperOptions::max_move_spacings)
  OptimizeReport optimize;
};

// Intermediate results, for tools that show them (the viewer's chart table, `mcgim chartify`).
struct BuildArtifacts {
  Topology topology;
  Charts charts;
  Atlas atlas;
  Layout layout;
};

Result<GeometryImage> build(const Mesh& mesh, const BuildOptions& options, Progress& progress = nullProgress(),
                            BuildReport* report = nullptr, BuildArtifacts* artifacts = nullptr);

// Options as the text stored in the MCGIM header ("charts=25 budget=65536 seed=1 ...").
std::string describeOptions(const BuildOptions& options);

}  // namespace mcgim
