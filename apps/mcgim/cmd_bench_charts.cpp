// mcgim bench charts: the chart count against the budget (Figure 13). Per mesh and budget, a full build (one level,
// §4.6 on) at every fixed count and one with --charts auto, each measured against the mesh (geometry PSNR); the
// table shows auto's count and PSNR beside the best fixed count's and the 25-chart default's, and the time of auto
// (search and build) per the 25-chart build's.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "chart_count.h"
#include "cli.h"
#include "json_report.h"

namespace mcgim::cli {

namespace {

// The options of `bench charts`.
struct ChartsBenchArgs {
  std::vector<std::string> meshes{"assets/horse.ply", "assets/stanford-bunny.obj", "assets/rocker-arm.off",
                                  "assets/fandisk.obj"};
  std::vector<size_t> budgets{16384, 65536};
  size_t samples = 1000000;
  bool json = false;
};

// One build: its count, PSNR (-inf when it failed) and seconds.
struct ChartsBuild {
  int charts = 0;
  double geometry_psnr = -std::numeric_limits<double>::infinity();
  double seconds = 0;
  std::string error;
};

// One mesh at one budget: every fixed count, then auto.
struct ChartsRow {
  std::string mesh;
  size_t budget = 0;
  std::vector<ChartsBuild> fixed;
  ChartsBuild automatic;
  std::vector<ChartCountTry> tries;
  const ChartsBuild& best() const {
    const ChartsBuild* b = &fixed.front();
    for (const ChartsBuild& f : fixed)
      if (f.geometry_psnr > b->geometry_psnr) b = &f;
    return *b;
  }
  const ChartsBuild* fixed25() const {
    for (const ChartsBuild& f : fixed)
      if (f.charts == 25) return &f;
    return nullptr;
  }
};

ChartsBuild timedBuild(const Mesh& mesh, BuildOptions options, size_t samples, BuildReport& report) {
  ChartsBuild b;
  b.charts = options.chartify.charts;
  const auto start = std::chrono::steady_clock::now();
  auto image = build(mesh, options, nullProgress(), &report);
  b.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!image) {
    b.error = image.error().message;
    return b;
  }
  const SourceError e = measureSourceError(mesh, *image, samples);
  b.geometry_psnr = e.rms > 0 ? -20 * std::log10(e.rms) : std::numeric_limits<double>::infinity();
  if (options.auto_charts) b.charts = report.chart_count;
  return b;
}

ChartsRow chartsRow(const Mesh& mesh, size_t budget, const ChartsBenchArgs& a) {
  ChartsRow row;
  row.mesh = mesh.source;
  row.budget = budget;
  BuildOptions options;
  options.pack.budget = budget;
  for (int charts : ChartCountOptions{}.candidates) {
    options.chartify.charts = charts;
    BuildReport report;
    row.fixed.push_back(timedBuild(mesh, options, a.samples, report));
  }
  options.auto_charts = true;
  BuildReport report;
  row.automatic = timedBuild(mesh, options, a.samples, report);
  row.tries = report.chart_count_tries;
  return row;
}

void printChartsRow(const ChartsRow& r) {
  std::printf("%-26s %7zu ", r.mesh.c_str(), r.budget);
  for (const ChartsBuild& f : r.fixed) std::printf(" %6.2f", f.geometry_psnr);
  const ChartsBuild* d = r.fixed25();
  std::printf("   %3d %6.2f   %3d %6.2f  %+5.2f  %+5.2f  x%.2f\n", r.best().charts, r.best().geometry_psnr,
              r.automatic.charts, r.automatic.geometry_psnr, r.automatic.geometry_psnr - r.best().geometry_psnr,
              d ? r.automatic.geometry_psnr - d->geometry_psnr : NAN, d ? r.automatic.seconds / d->seconds : NAN);
  std::fflush(stdout);
}

nlohmann::json chartsBuildJson(const ChartsBuild& b) {
  return {{"charts", b.charts},
          {"geometry_psnr_db", finiteOrNull(b.geometry_psnr)},
          {"seconds", b.seconds},
          {"error", b.error.empty() ? nlohmann::json() : nlohmann::json(b.error)}};
}

nlohmann::json chartsRowJson(const ChartsRow& r) {
  nlohmann::json fixed = nlohmann::json::array(), tries = nlohmann::json::array();
  for (const ChartsBuild& f : r.fixed) fixed.push_back(chartsBuildJson(f));
  for (const ChartCountTry& t : r.tries)
    tries.push_back({{"charts", t.charts}, {"geometry_psnr_db", t.built ? finiteOrNull(t.geometry_psnr) : nullptr}});
  const ChartsBuild* d = r.fixed25();
  return {{"mesh", r.mesh},
          {"budget", r.budget},
          {"fixed", fixed},
          {"auto", chartsBuildJson(r.automatic)},
          {"auto_tries", tries},
          {"best_charts", r.best().charts},
          {"auto_minus_best_db", finiteOrNull(r.automatic.geometry_psnr - r.best().geometry_psnr)},
          {"auto_minus_default_db", d ? finiteOrNull(r.automatic.geometry_psnr - d->geometry_psnr) : nullptr},
          {"auto_per_default_seconds", d ? finiteOrNull(r.automatic.seconds / d->seconds) : nullptr}};
}

// `mcgim bench charts`: a row per mesh and budget, the worst figures of auto; 1 when a mesh cannot be read.
int runChartsBench(const ChartsBenchArgs& a) {
  if (!a.json) {
    std::printf("%-26s %7s ", "mesh", "budget");
    for (int charts : ChartCountOptions{}.candidates) std::printf(" %6d", charts);
    std::printf("   best (dB)    auto (dB)  -best  -25   time/25  (geometry PSNR, dB)\n");
  }
  nlohmann::json rows = nlohmann::json::array();
  double worst_best = INFINITY, worst_default = INFINITY, worst_time = 0;
  for (const std::string& path : a.meshes) {
    auto mesh = loadMesh(path);
    if (!mesh) return fail(mesh.error());
    for (size_t budget : a.budgets) {
      const ChartsRow row = chartsRow(*mesh, budget, a);
      if (!a.json) printChartsRow(row);
      rows.push_back(chartsRowJson(row));
      worst_best = std::min(worst_best, row.automatic.geometry_psnr - row.best().geometry_psnr);
      if (const ChartsBuild* d = row.fixed25()) {
        worst_default = std::min(worst_default, row.automatic.geometry_psnr - d->geometry_psnr);
        worst_time = std::max(worst_time, row.automatic.seconds / d->seconds);
      }
    }
  }
  if (a.json) {
    printJson({{"samples", a.samples},
               {"rows", rows},
               {"worst_auto_minus_best_db", finiteOrNull(worst_best)},
               {"worst_auto_minus_default_db", finiteOrNull(worst_default)},
               {"worst_auto_per_default_seconds", worst_time}});
    return 0;
  }
  std::printf("auto: at worst %+.2f dB from the best fixed count, %+.2f dB from 25 charts, x%.2f the time of 25\n",
              worst_best, worst_default, worst_time);
  return 0;
}

}  // namespace

void addChartsBench(CLI::App& bench, Handler& handler) {
  auto* cmd = bench.add_subcommand(
      "charts", "the chart count for the budget: every fixed count beside --charts auto, PSNR and time");
  auto a = std::make_shared<ChartsBenchArgs>();
  cmd->add_option("--meshes", a->meshes, "meshes")->capture_default_str()->delimiter(',');
  cmd->add_option("--budgets", a->budgets, "sample budgets")->capture_default_str()->delimiter(',');
  cmd->add_option("--samples", a->samples, "area-uniform samples per surface of each PSNR")->capture_default_str();
  cmd->add_flag("--json", a->json, "print one JSON object instead of the text (keys: README, JSON output)");
  cmd->callback([&handler, a] { handler = [a] { return runChartsBench(*a); }; });
}

}  // namespace mcgim::cli
