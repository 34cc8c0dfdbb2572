// The builder's recovery policy: what build does when pack, sample or zipper refuse a layout. Stages report a
// typed Error::Remedy; packSampleZipper dispatches on it in one loop. Internal to mcgim_build.
#pragma once

#include <chrono>
#include <functional>
#include <optional>
#include <vector>

#include "build.h"

namespace mcgim::detail {

// Adds the seconds a scope takes to report->times under `name` (a stage run again adds up); null: no report.
class StageClock {
 public:
  StageClock(BuildReport* report, Progress& progress, const char* name);
  ~StageClock();
  StageClock(const StageClock&) = delete;
  StageClock& operator=(const StageClock&) = delete;

 private:
  BuildReport* report_;
  const char* name_;
  std::chrono::steady_clock::time_point start_;
};

// Which remedies packSampleZipper may take. Enlargement (Remedy::Enlarge) is always allowed.
struct Recovery {
  // The pack options an attempt starts from (the first, after a split, when accepting the far moves), given
  // the charts and the scale of the last layout packed (0 before any).
  std::function<PackOptions(const BuildArtifacts& a, double last_scale)> restart;
  int max_splits = 0;            // Remedy::Split: charts split and re-parametrized up to this many times
  bool accept_far_moves = true;  // Remedy::Split once the splits are used up: zipper keeps its far moves
  bool search_budget = false;    // a Budget error left: search for the smallest budget that works
  std::chrono::steady_clock::time_point build_start;  // search_budget: the search's deadline counts from it
};

// What packSampleZipper changed on the way, for the report.
struct RecoveryReport {
  size_t split_charts = 0;  // charts added by splits
  bool far_moves_accepted = false;
  PackOptions pack;  // the pack options of the last attempt (its chart_scale: the enlargements)
};

// pack → sample → zipper (§4.3–4.5) of `a.charts` / `a.atlas` under recovery.restart's options, with the remedies
// `recovery` allows: Enlarge grows the named charts' scales and packs again (§4.4 annuli), Split splits the named
// charts and parametrizes again (the charts change: a.charts, a.atlas), Split with no splits left accepts the far
// moves. On success a.layout holds the layout zippered. `packed`: the first pack's layout when it is already
// known (chooseSeed packed these charts with options.pack); `maps`: the cache parametrize keeps maps in.
Result<ZipperedImage> packSampleZipper(const Mesh& mesh, const BuildOptions& options, const Recovery& recovery,
                                       BuildArtifacts& a, ParamCache& maps, RecoveryReport& recovered,
                                       BuildReport* report, Progress& progress,
                                       std::optional<Layout> packed = std::nullopt);

// §4.4 samples a mesh hole only as finely as its charts: the charts around a boundary loop expected to get
// fewer than a dozen samples at `budget` get a larger scale before packing. Empty when every loop has enough.
std::vector<double> smallHoleChartScale(const Mesh& mesh, const Topology& topology, const Charts& charts,
                                        const Atlas& atlas, size_t budget);

// The charts a pack option's chart_scale enlarges (multiplier above 1).
size_t enlargedCharts(const std::vector<double>& chart_scale);

// The holes of `mesh` too small for options.pack.budget (close_holes.h), closed; `seconds` what that took
// (not `ran` with close_holes.min_samples 0).
struct SurfaceClosing {
  ClosedHoles closed;
  bool ran = false;
  double seconds = 0;
};
SurfaceClosing closeHoles(const Mesh& mesh, const BuildOptions& options, Progress& progress);
// The counts of `c` into `report` (none: nothing), and its time as the first stage, "close holes".
void recordClosedHoles(BuildReport* report, const SurfaceClosing& c);
// Names the holes closed on `image` (kClosedHolesAttribute; nothing when none was).
void markClosedHoles(GeometryImage& image, size_t holes);

// build()'s image, with what its remedies changed (buildLevels builds the coarser levels from it).
Result<GeometryImage> buildFinest(const Mesh& mesh, const BuildOptions& options, Progress& progress,
                                  BuildReport* report, BuildArtifacts& a, RecoveryReport& recovered);

// The image at the pipeline's end: its chart count, source and the header "options" of `built` (so that the
// MCGIM can be rebuilt from it).
GeometryImage finishImage(ZipperedImage zippered, const Mesh& mesh, const BuildArtifacts& a, const BuildOptions& built);

}  // namespace mcgim::detail
