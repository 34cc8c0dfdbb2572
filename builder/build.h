// The whole builder pipeline (§4), top to bottom: chartify → parametrize → pack → sample → zipper → optimize.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "close_holes.h"
#include "optimize.h"
#include "reconstruct.h"

namespace mcgim {

struct BuildOptions {
  CloseHolesOptions close_holes;  // before §4.1, at pack.budget
  ChartifyOptions chartify;
  ParametrizeOptions parametrize;
  PackOptions pack;
  SampleOptions sample;
  ZipperOptions zipper;
  OptimizeOptions optimize;
  bool optimize_enabled = true;
  // The chart count chosen for the budget (chart_count.h) instead of chartify.charts.
  bool auto_charts = false;
  // Chartification seeds tried (beyond the paper, whose Lloyd clustering starts from a random face): seeds
  // chartify.seed .. chartify.seed + seed_tries − 1 are each chartified, parametrized and packed, and the one
  // whose packing holds the most defined samples (the finest sampling the budget allows; ties: the lower seed)
  // goes on through the pipeline (the partition decides the packing).
  int seed_tries = 1;
  // After a Budget error, build searches for the smallest budget that works (bisection over whole pack →
  // sample → zipper runs) until this many seconds after build began (at least a quarter of them after the
  // search began), stopping the run in flight then, and reports what it found; 0 reports the error as it came.
  // The remedies before (enlargements, splits) are bounded by count, not by time, so whether a build succeeds
  // never depends on the machine's speed.
  double budget_search_seconds = 20;
  // Levels of detail (buildLevels): 1 is build()'s one image; 0 adds levels while the coarsest has more than
  // kAutoCoarsestSamples defined samples (the coarsest ends with about 1,000: between a quarter of that and it).
  int levels = 1;
  // §4.6 outer iterations of the levels after 0 (optimize.outer_iterations is level 0's); the iterations also
  // stop once no step lowers the energy.
  int coarse_outer_iterations = 32;
  // Levels from 2 on try this many budgets, 3% apart below a quarter of the finer level's samples, and keep
  // the one of the lowest RMS error (1: one budget; needs level_error_samples > 0).
  int coarse_budget_tries = 3;
  // Area-uniform samples on each surface for every level's SourceError (0: not measured).
  size_t level_error_samples = 100000;
};

constexpr size_t kAutoCoarsestSamples = 2000;

// One level of a chain (buildLevels), level 0 the finest.
struct LevelReport {
  size_t budget = 0;  // the sample budget it was packed under
  int width = 0, height = 0;
  size_t defined_samples = 0, triangles = 0;
  double packing_efficiency = 0;
  double scale = 0;  // the packing's common scale, samples per uv unit (Layout::scale)
  size_t enlarged_charts = 0;
  bool far_moves_accepted = false;
  std::optional<SourceError> error;
  double seconds = 0;  // pack, sample, zipper, optimize and the error measurement of this level
};

// One chartification seed of BuildOptions::seed_tries and the packing it gave (0 samples when none fitted).
struct SeedTry {
  uint64_t seed = 0;
  size_t defined_samples = 0;
  double packing_efficiency = 0;
};

// One count tried by BuildOptions::auto_charts (chart_count.h): its level 0's geometry PSNR (dB), or the error.
struct ChartCountTry {
  int charts = 0;
  bool built = false;
  double geometry_psnr = 0;
  double seconds = 0;
  std::string error;
};

struct StageTime {
  std::string stage;
  double seconds = 0;
};

// Every stage's figures, shared by the CLI, tests, benchmarks and the viewer.
struct BuildReport {
  std::vector<StageTime> times;
  // Mesh holes too small for the budget, closed before chartification (close_holes.h), the faces that closed
  // them, and the small loops kept open (an open part's rim, a slit).
  size_t closed_holes = 0, closed_hole_faces = 0, small_loops_kept = 0;
  ChartifyMetrics chartify;
  double stretch_efficiency = 0;
  size_t flipped_triangles = 0, param_repairs = 0;
  int width = 0, height = 0;
  double packing_efficiency = 0;
  // PackOptions::grow_charts: the walk's packing efficiency before growth, the charts grown, and the stretch
  // efficiency as packed (every chart at its placed scale; stretch_efficiency is the parametrization's).
  double walk_packing_efficiency = 0;
  size_t grown_charts = 0;
  double packed_stretch_efficiency = 0;
  ReconstructionStats reconstruction;
  size_t cut_node_samples = 0, unified_samples = 0;
  // Charts given a larger scale than the common one (too coarse to sample as disks or to keep a hole open,
  // §4.4), and the largest of their multipliers (1 when none).
  size_t enlarged_charts = 0;
  double largest_chart_scale = 1;
  size_t split_charts = 0;  // charts added by splitting charts sampled across a uv gap (chartify's count includes them)
  size_t reused_maps = 0;   // chart maps a split round took from the earlier rounds (ParamCache) instead of flattening
  bool far_moves_accepted = false;  // samples still moved far after the splits (ZipperOptions::max_move_spacings)
  OptimizeReport optimize;
  uint64_t seed = 0;                // the chartification seed built
  std::vector<SeedTry> seed_tries;  // with BuildOptions::seed_tries > 1, every seed tried, in order
  std::vector<LevelReport> levels;  // buildLevels: every level built, finest first
  std::string chain_end;            // buildLevels with levels = 0: why no coarser level was added
  // BuildOptions::auto_charts: every count tried, in order (the one built is chartify.charts), and the search's
  // seconds (also the "chart count" stage of `times`).
  std::vector<ChartCountTry> chart_count_tries;
  int chart_count = 0;  // the count chosen
  double chart_count_seconds = 0;
};

// Intermediate results, for tools that show them (the viewer's chart table, `mcgim chartify`).
struct BuildArtifacts {
  // When holes were closed: the input with them closed (close_holes.h), which the charts index and `topology`
  // describes; none when the stages ran on the input itself.
  std::optional<Mesh> closed_mesh;
  Topology topology;
  Charts charts;
  Atlas atlas;
  Layout layout;
};

// BuildOptions::seed_tries: the seeds options.chartify.seed, +1, ... each chartified, parametrized and packed
// (options.pack); the one whose packing holds the most defined samples wins (ties: the lower seed; the first
// when none fits). Deterministic.
struct SeedChoice {
  uint64_t seed = 0;
  Charts charts;
  Atlas atlas;
  ParamCache maps;               // the winner's chart maps, so parametrizing its charts again is a lookup
  std::optional<Layout> layout;  // the winner's packing (none when no seed fitted)
  std::vector<SeedTry> tries;
};
SeedChoice chooseSeed(const Mesh& mesh, const Topology& topology, const BuildOptions& options,
                      Progress& progress = nullProgress());

// The whole pipeline: holes too small for the budget closed (close_holes.h) → chartify (§4.1; seed_tries
// seeds) → parametrize (§4.2) → pack (§4.3) → sample (§4.4) → zipper (§4.5) → optimize (§4.6). The image
// records the holes closed (kClosedHolesAttribute). When pack, sample or zipper refuse, build takes the remedy their
// error names (Error::Remedy: enlarge the charts named, split them, accept far moves) and, for a Budget error left,
// searches for the smallest budget that works and names it (budget_search_seconds).
Result<GeometryImage> build(const Mesh& mesh, const BuildOptions& options, Progress& progress = nullProgress(),
                            BuildReport* report = nullptr, BuildArtifacts* artifacts = nullptr);

// The stages buildUntil can stop after.
enum class Stage { Chartify, Parametrize, Pack };

// The pipeline as build() runs it, through `last`: the artifacts up to it (topology and charts; the atlas; the
// layout of build()'s first packing: small holes' charts enlarged, no remedies). Errors: an empty mesh, pack's.
// The report gets the seed (and seed tries) and, from Parametrize on, the stretch efficiency.
Result<BuildArtifacts> buildUntil(const Mesh& mesh, const BuildOptions& options, Stage last,
                                  Progress& progress = nullProgress(), BuildReport* report = nullptr);

// A level-of-detail chain: chartify and parametrize once (§4.1–4.2), then for every level pack → sample →
// zipper → optimize (§4.3–4.6) with the same charts, so that every level is watertight with the mesh's
// topology by itself. Level k+1 is packed under a budget of a quarter of level k's samples (width × height),
// lowered until it also has at most a quarter of level k's defined samples. Coarser levels take the
// enlargement remedy (a chart's scale) but not a split (it would change the charts): where one would be
// needed the far moves are accepted. Every level gets `error` (level_error_samples; none when 0), the
// attributes "charts_id" (the same in every level: a hash of the face → chart map) and, when holes were closed,
// kClosedHolesAttribute; `error` is measured against `mesh` as given, small holes open.
// With options.levels = 0, a level that cannot be built ends the chain (report->chain_end says why); with
// levels = L > 1, it is an error naming the level. Level 0 is build()'s image (budget search included).
Result<std::vector<GeometryImage>> buildLevels(const Mesh& mesh, const BuildOptions& options,
                                               Progress& progress = nullProgress(), BuildReport* report = nullptr,
                                               BuildArtifacts* artifacts = nullptr);

// The surface distance between `image`'s reconstruction and `mesh` (GeometryImage::error).
SourceError measureSourceError(const Mesh& mesh, const GeometryImage& image, size_t samples, uint64_t seed = 1);

// Options as the text stored in the MCGIM header ("charts=25 budget=65536 seed=1 ...").
std::string describeOptions(const BuildOptions& options);
// describeOptions and every other option a build's result depends on that the command line sets: levels, seeds,
// chart growth and smoothing, the §4.6 iterations, smoothness and regularization, the coarse levels' iterations
// and tries, the error samples, the budget search time. Equal texts: equal options, as far as a build's output
// goes (a key for caches and resumable builds).
std::string describeAllOptions(const BuildOptions& options);

}  // namespace mcgim
