// Levels of detail (buildLevels): level 0 as build() makes it, then coarser levels with its charts.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <optional>
#include <string>

#include "build.h"
#include "chart_count.h"
#include "metrics.h"
#include "remedies.h"

namespace mcgim {
namespace {

// The budgets a coarse level tries fall by this fraction each (BuildOptions::coarse_budget_tries).
constexpr double kCoarseBudgetStep = 0.03;

double secondsSince(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// FNV-1a (from kLegacyFnvOffset) of the face → chart map, each chart 4 bytes low first: equal in every level of
// one chain.
std::string chartsId(const Charts& charts) {
  uint64_t h = kLegacyFnvOffset;
  for (uint32_t c : charts.face_chart) {
    const char bytes[4] = {char(c & 0xFF), char((c >> 8) & 0xFF), char((c >> 16) & 0xFF), char(c >> 24)};
    h = fnv1a64(std::string_view(bytes, 4), h);
  }
  return hex64(h);
}

// Level 0's enlargements (`chart_scale`) and those the small holes need at `budget`, the larger of the two.
std::vector<double> coarseChartScale(const Mesh& mesh, const BuildArtifacts& a, const std::vector<double>& chart_scale,
                                     size_t budget) {
  std::vector<double> start = chart_scale;
  const std::vector<double> holes = detail::smallHoleChartScale(mesh, a.topology, a.charts, a.atlas, budget);
  if (start.empty()) return holes;
  for (size_t c = 0; c < holes.size() && c < start.size(); ++c) start[c] = std::max(start[c], holes[c]);
  return start;
}

// A coarser level with level 0's charts and atlas (`a`; its layout is overwritten): packed under `budget`,
// lowered until the image has at most `max_defined` defined samples; `chart_scale` are level 0's enlargements.
// Enlargement is its remedy, never a split (every level has the same charts): the far moves are accepted.
Result<GeometryImage> buildCoarser(const Mesh& mesh, BuildArtifacts& a, const BuildOptions& options,
                                   const std::vector<double>& chart_scale, size_t budget, size_t max_defined,
                                   double scale_hint, Progress& progress, LevelReport& level) {
  constexpr int kMaxTries = 4;
  Result<ZipperedImage> zippered = makeError(ErrorCode::Internal, "not zippered");
  detail::RecoveryReport recovered;
  for (int t = 0; t < kMaxTries; ++t) {
    detail::Recovery recovery;
    recovery.restart = [&, start = coarseChartScale(mesh, a, chart_scale, budget)](const BuildArtifacts&, double) {
      PackOptions po = options.pack;
      po.budget = budget;
      po.start_scale_hint = scale_hint;
      po.chart_scale = start;
      return po;
    };
    ParamCache maps;
    recovered = {};
    zippered = packSampleZipper(mesh, options, recovery, a, maps, recovered, nullptr, progress);
    level.far_moves_accepted = recovered.far_moves_accepted;
    if (!zippered) return zippered.error();
    level.width = a.layout.width;
    level.height = a.layout.height;
    level.scale = a.layout.scale;
    const size_t defined = countDefined(zippered->image);
    if (defined <= max_defined) break;
    if (t + 1 == kMaxTries)
      return makeError(ErrorCode::Budget, std::to_string(defined) + " defined samples at budget " +
                                              std::to_string(budget) + ", more than a quarter of the finer level's");
    const double shrink = double(max_defined) / double(defined) * 0.99;
    budget = std::min(budget - 1, size_t(double(budget) * shrink));
    scale_hint = a.layout.scale * std::sqrt(shrink);
  }
  level.budget = budget;
  level.enlarged_charts = detail::enlargedCharts(recovered.pack.chart_scale);
  OptimizeOptions oo = options.optimize;
  oo.outer_iterations = options.coarse_outer_iterations;
  if (options.optimize_enabled) zippered = optimize(mesh, *zippered, oo, nullptr, progress);  // §4.6
  BuildOptions built = options;
  built.pack.budget = budget;
  return detail::finishImage(std::move(*zippered), mesh, a, built);
}

LevelReport describeLevel(const GeometryImage& image, size_t budget) {
  LevelReport r;
  r.budget = budget;
  r.width = image.width;
  r.height = image.height;
  const ReconstructionStats stats = measureReconstruction(image);
  r.defined_samples = stats.defined_samples;
  r.triangles = stats.triangles;
  r.packing_efficiency = stats.packing_efficiency;
  return r;
}

// Level k below `finer` (coarse_budget_tries budgets from level 2 on; the one of the lowest RMS error against
// `reference` wins). Errors: the first budget's.
Result<GeometryImage> bestCoarseLevel(const Mesh& mesh, const Mesh& reference, BuildArtifacts& work,
                                      const BuildOptions& options, const std::vector<double>& chart_scale, size_t k,
                                      const GeometryImage& finer, const LevelReport& finer_report, Progress& progress,
                                      LevelReport& best_report) {
  // A quarter of the samples at about half the scale: the walk starts near it (PackOptions::start_scale_hint).
  const int tries = k >= 2 && options.level_error_samples > 0 ? std::max(1, options.coarse_budget_tries) : 1;
  std::optional<GeometryImage> best;
  Error first_error = makeError(ErrorCode::Internal, "no level built");
  for (int t = 0; t < tries; ++t) {
    LevelReport r;
    const size_t budget = size_t(double(finer.size() / 4) * (1.0 - kCoarseBudgetStep * t));
    const double hint = finer_report.scale * 0.5 * std::sqrt(double(budget) / double(finer.size() / 4));
    auto image =
        buildCoarser(mesh, work, options, chart_scale, budget, finer_report.defined_samples / 4, hint, progress, r);
    if (!image) {
      if (t == 0) first_error = image.error();
      continue;
    }
    if (options.level_error_samples > 0) {
      progress.stage("level error");
      image->error = measureSourceError(reference, *image, options.level_error_samples);
    }
    if (!best || image->error->rms < best->error->rms) {
      best = std::move(*image);
      best_report = r;
    }
  }
  if (!best) return first_error;
  return std::move(*best);
}

// The report of a level built: its figures, and what building it took.
LevelReport levelReport(const GeometryImage& image, const LevelReport& built) {
  LevelReport d = describeLevel(image, built.budget);
  d.enlarged_charts = built.enlarged_charts;
  d.scale = built.scale;
  d.far_moves_accepted = built.far_moves_accepted;
  d.error = image.error;
  return d;
}

}  // namespace

SourceError measureSourceError(const Mesh& mesh, const GeometryImage& image, size_t samples, uint64_t seed) {
  const Mesh approx = reconstructionMesh(image, /*weld=*/false);
  CompareOptions co;
  co.samples = samples;
  co.seed = seed;
  const DistanceReport d = compareSurfaces(mesh, {}, approx, {}, co);
  SourceError e;
  e.samples = d.samples;
  if (d.diagonal > 0) {
    e.rms = std::max(d.rms_ref_to_approx, d.rms_approx_to_ref) / d.diagonal;
    e.max = std::max(d.max_ref_to_approx, d.max_approx_to_ref) / d.diagonal;
  }
  return e;
}

namespace {

// Level 0 of a chain and what the coarser levels are built from.
struct Finest {
  GeometryImage image;
  BuildArtifacts a;
  detail::RecoveryReport recovered;
  BuildReport report;
  LevelReport level;
};

// build()'s image (buildFinest) of `mesh` with its SourceError against `reference` at options.level_error_samples.
Result<Finest> finestLevel(const Mesh& mesh, const Mesh& reference, const BuildOptions& options, Progress& progress) {
  const auto start = std::chrono::steady_clock::now();
  Finest f;
  auto image = detail::buildFinest(mesh, options, progress, &f.report, f.a, f.recovered);
  if (!image) return image.error();
  if (options.level_error_samples > 0) {
    progress.stage("level error");
    image->error = measureSourceError(reference, *image, options.level_error_samples);
  }
  LevelReport built;
  built.budget = options.pack.budget;
  built.enlarged_charts = detail::enlargedCharts(f.recovered.pack.chart_scale);
  built.far_moves_accepted = f.recovered.far_moves_accepted;
  built.scale = f.a.layout.scale;
  f.level = levelReport(*image, built);
  f.level.seconds = secondsSince(start);
  f.image = std::move(*image);
  return f;
}

// BuildOptions::auto_charts (chart_count.h): finestLevel at each count the climb tries, the chosen one kept, its
// report with the tries and a "chart count" stage (the other counts' seconds). Error: the first count's.
Result<Finest> chosenFinestLevel(const Mesh& mesh, const Mesh& reference, const BuildOptions& options,
                                 Progress& progress) {
  BuildOptions run = options;
  run.auto_charts = false;
  const ChartCountOptions count_options;
  run.level_error_samples = count_options.samples;
  std::optional<Finest> best;  // the best count so far (the climb ends at the best of the counts tried)
  double best_psnr = -std::numeric_limits<double>::infinity();
  std::optional<Error> first_error;
  auto choice = climbChartCount(count_options, [&](int charts) {
    run.chartify.charts = charts;
    progress.stage(("charts " + std::to_string(charts)).c_str());
    const auto start = std::chrono::steady_clock::now();
    auto f = finestLevel(mesh, reference, run, progress);
    ChartCountTry t;
    t.charts = charts;
    t.seconds = secondsSince(start);
    if (!f) {
      t.error = f.error().message;
      if (!first_error) first_error = f.error();
      return t;
    }
    t.built = true;
    const double rms = f->image.error->rms;
    t.geometry_psnr = rms > 0 ? -20 * std::log10(rms) : std::numeric_limits<double>::infinity();
    if (t.geometry_psnr > best_psnr) {
      best_psnr = t.geometry_psnr;
      best = std::move(*f);
    }
    return t;
  });
  if (!choice) return first_error ? *first_error : choice.error();
  if (!best) return makeError(ErrorCode::Internal, "chart count: no build kept");
  Finest f = std::move(*best);
  double others = 0;
  for (const ChartCountTry& t : choice->tries) others += t.charts == choice->charts ? 0 : t.seconds;
  f.report.times.insert(f.report.times.begin(), StageTime{"chart count", others});
  f.report.chart_count_tries = choice->tries;
  f.report.chart_count = choice->charts;
  f.report.chart_count_seconds = choice->seconds;
  return f;
}

}  // namespace

Result<std::vector<GeometryImage>> buildLevels(const Mesh& input, const BuildOptions& requested, Progress& progress,
                                               BuildReport* report, BuildArtifacts* artifacts) {
  if (requested.levels < 0 || requested.levels > int(kMaxLevels))
    return makeError(ErrorCode::BadUsage, "levels must be 0 (automatic) to " + std::to_string(kMaxLevels));
  detail::SurfaceClosing closing = detail::closeHoles(input, requested, progress);
  const size_t holes = closing.closed.holes;
  const Mesh& mesh = holes > 0 ? closing.closed.mesh : input;  // what the stages run on
  auto finest = requested.auto_charts ? chosenFinestLevel(mesh, input, requested, progress)
                                      : finestLevel(mesh, input, requested, progress);
  if (!finest) return finest.error();
  BuildOptions options = requested;  // the coarser levels': the count chosen
  if (options.auto_charts) options.chartify.charts = finest->report.chart_count;
  options.auto_charts = false;
  BuildArtifacts& a = finest->a;
  const detail::RecoveryReport& recovered = finest->recovered;
  std::vector<LevelReport> reports{finest->level};
  if (report) *report = std::move(finest->report);
  std::vector<GeometryImage> levels;
  levels.push_back(std::move(finest->image));
  const bool automatic = options.levels == 0;
  std::string chain_end;
  BuildArtifacts work = a;  // the coarser levels' layouts
  for (size_t k = 1; automatic ? k < kMaxLevels : k < size_t(options.levels); ++k) {
    if (automatic && reports.back().defined_samples <= kAutoCoarsestSamples) {
      chain_end = "level " + std::to_string(k - 1) + " has " + std::to_string(reports.back().defined_samples) +
                  " defined samples, at most " + std::to_string(kAutoCoarsestSamples);
      break;
    }
    const auto level_start = std::chrono::steady_clock::now();
    progress.stage(("level " + std::to_string(k)).c_str());
    LevelReport r;
    auto level = bestCoarseLevel(mesh, input, work, options, recovered.pack.chart_scale, k, levels.back(),
                                 reports.back(), progress, r);
    if (!level) {
      const std::string why = "level " + std::to_string(k) + " (budget " + std::to_string(levels.back().size() / 4) +
                              "): " + level.error().message;
      if (automatic) {
        chain_end = why;
        break;
      }
      return makeError(level.error().code, (mesh.source.empty() ? "" : mesh.source + ": ") + why);
    }
    levels.push_back(std::move(*level));
    reports.push_back(levelReport(levels.back(), r));
    reports.back().seconds = secondsSince(level_start);
  }
  if (automatic && chain_end.empty() && levels.size() == kMaxLevels)
    chain_end = std::to_string(kMaxLevels) + " levels, the most a file holds";
  const std::string id = chartsId(a.charts);
  for (GeometryImage& level : levels) {
    level.attributes["charts_id"] = id;
    detail::markClosedHoles(level, holes);
  }
  if (report) {
    report->levels = std::move(reports);
    report->chain_end = chain_end;
  }
  detail::recordClosedHoles(report, closing);
  if (artifacts) {
    *artifacts = std::move(a);
    if (holes > 0) artifacts->closed_mesh = std::move(closing.closed.mesh);
  }
  return levels;
}

}  // namespace mcgim
