#include "chart_count.h"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <optional>

namespace mcgim {

namespace {

double secondsSince(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// Candidate `charts` built as chooseChartCount describes and measured.
ChartCountTry tryCount(const Mesh& mesh, const BuildOptions& options, const ChartCountOptions& o, int charts,
                       std::optional<Error>& first_error) {
  const auto start = std::chrono::steady_clock::now();
  BuildOptions run = options;
  run.chartify.charts = charts;
  run.optimize_enabled = false;
  run.levels = 1;
  run.auto_charts = false;
  ChartCountTry t;
  t.charts = charts;
  auto image = build(mesh, run);
  if (image) {
    const SourceError e = measureSourceError(mesh, *image, o.samples);
    t.built = true;
    t.geometry_psnr = e.rms > 0 ? -20 * std::log10(e.rms) : std::numeric_limits<double>::infinity();
  } else {
    t.error = image.error().message;
    if (!first_error) first_error = image.error();
  }
  t.seconds = secondsSince(start);
  return t;
}

double score(const ChartCountTry& t) { return t.built ? t.geometry_psnr : -std::numeric_limits<double>::infinity(); }

}  // namespace

Result<ChartCountChoice> chooseChartCount(const Mesh& mesh, const BuildOptions& options,
                                          const ChartCountOptions& count_options, Progress& progress) {
  const auto start = std::chrono::steady_clock::now();
  const std::vector<int>& c = count_options.candidates;
  if (c.empty()) return makeError(ErrorCode::BadUsage, "chart count search: no candidate counts");
  size_t at = 0;
  for (size_t i = 1; i < c.size(); ++i)
    if (std::abs(c[i] - count_options.start) < std::abs(c[at] - count_options.start)) at = i;
  ChartCountChoice choice;
  std::vector<std::optional<ChartCountTry>> tried(c.size());
  std::optional<Error> first_error;
  auto evaluate = [&](size_t i) -> const ChartCountTry& {
    if (!tried[i]) {
      progress.stage(("charts " + std::to_string(c[i])).c_str());
      tried[i] = tryCount(mesh, options, count_options, c[i], first_error);
      choice.tries.push_back(*tried[i]);
    }
    return *tried[i];
  };
  evaluate(at);
  for (;;) {  // the better neighbour while it gains
    size_t best = at;
    for (size_t n : {at - 1, at + 1})  // at - 1 wraps past 0 to a value outside the candidates
      if (n < c.size() && score(evaluate(n)) > score(evaluate(best))) best = n;
    if (best == at) break;
    at = best;
  }
  choice.seconds = secondsSince(start);
  if (!tried[at]->built) return *first_error;
  choice.charts = c[at];
  return choice;
}

}  // namespace mcgim
