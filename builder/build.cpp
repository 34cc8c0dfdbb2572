// The builder pipeline (§4): each stage a pure function of the previous stages' outputs.
#include "build.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

namespace mcgim {
namespace {

class StageClock {
 public:
  StageClock(BuildReport* report, Progress& progress, const char* name) : report_(report), name_(name) {
    progress.stage(name);
    progress.update(0);
    start_ = std::chrono::steady_clock::now();
  }
  ~StageClock() {
    if (report_) {
      double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
      report_->times.push_back({name_, s});
    }
  }

 private:
  BuildReport* report_;
  const char* name_;
  std::chrono::steady_clock::time_point start_;
};

// Whether pack → sample → zipper succeed at `budget` (the stages a budget decides).
bool budgetWorks(const Mesh& mesh, const BuildArtifacts& a, const BuildOptions& options, size_t budget) {
  PackOptions po = options.pack;
  po.budget = budget;
  auto layout = pack(mesh, a.charts, a.atlas, po);
  if (!layout) return false;
  auto sampled = sample(mesh, a.charts, a.atlas, *layout, options.sample);
  return sampled && zipper(mesh, a.topology, a.charts, *sampled, options.zipper);
}

// A Budget error of pack, sample or zipper, completed with the smallest budget that gets through all three:
// budgets grow by kBudgetGrowth from the one given until one works, then bisection between the last that
// failed and the first that worked (budgets need not be monotone, so it is the smallest found this way).
Error budgetError(const Mesh& mesh, const BuildArtifacts& a, const BuildOptions& options, Error error,
                  Progress& progress) {
  if (error.code != ErrorCode::Budget) return error;
  constexpr double kBudgetGrowth = 1.5;
  constexpr int kMaxGrowth = 10;  // up to 57 times the budget asked for
  // The search may not take much longer than the build that failed (meshes with many charts pack slowly).
  constexpr double kSearchSeconds = 20;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(kSearchSeconds);
  auto late = [&] { return std::chrono::steady_clock::now() > deadline; };
  progress.stage("budget search");
  size_t failed = options.pack.budget, works = 0;
  for (int i = 0; i < kMaxGrowth && works == 0 && !progress.cancelled() && !late(); ++i) {
    progress.update(double(i) / kMaxGrowth);
    size_t next = std::max(failed + 1, size_t(std::ceil(double(failed) * kBudgetGrowth)));
    if (budgetWorks(mesh, a, options, next)) works = next;
    else failed = next;
  }
  std::string head = (mesh.source.empty() ? std::string() : mesh.source + ": ") + error.message;
  if (works == 0)
    return makeError(ErrorCode::Budget, head + "; no budget up to " + std::to_string(failed) + " works" +
                                            (late() ? " (search stopped after 20 s)" : ""));
  while (works - failed > 1 && !progress.cancelled() && !late()) {
    size_t mid = failed + (works - failed) / 2;
    if (budgetWorks(mesh, a, options, mid)) works = mid;
    else failed = mid;
  }
  // pack's own suggestion (when it made one) is replaced by the end-to-end figure.
  if (size_t cut = head.find("; the smallest budget"); cut != std::string::npos) head.resize(cut);
  return makeError(ErrorCode::Budget, head + "; the smallest budget that fits is " + std::to_string(works));
}

}  // namespace

std::string describeOptions(const BuildOptions& o) {
  std::ostringstream s;
  s << "charts=" << o.chartify.charts << " lambda=" << o.chartify.lambda << " seed=" << o.chartify.seed
    << " budget=" << o.pack.budget << " orientations=" << o.pack.orientations << " max_aspect=" << o.pack.max_aspect
    << " optimize=" << (o.optimize_enabled ? 1 : 0);
  return s.str();
}

Result<GeometryImage> build(const Mesh& mesh, const BuildOptions& options, Progress& progress, BuildReport* report,
                            BuildArtifacts* artifacts) {
  if (mesh.faces.empty()) return makeError(ErrorCode::BadInput, mesh.source + ": the mesh has no faces");
  BuildArtifacts local;
  BuildArtifacts& a = artifacts ? *artifacts : local;

  {
    StageClock clock(report, progress, "chartify");
    a.topology = buildTopology(mesh);
    a.charts = chartify(mesh, a.topology, options.chartify, progress);
    if (report) report->chartify = measureCharts(a.charts);
  }
  {
    StageClock clock(report, progress, "parametrize");
    a.atlas = parametrize(mesh, a.charts, options.parametrize, progress);
    if (report) {
      report->stretch_efficiency = a.atlas.stretch_efficiency;
      report->flipped_triangles = a.atlas.flipped_triangles;
      report->param_repairs = a.atlas.repairs;
    }
  }
  Result<ZipperedImage> zippered = makeError(ErrorCode::Internal, "not zippered");
  {
    StageClock clock(report, progress, "pack");
    auto layout = pack(mesh, a.charts, a.atlas, options.pack, progress);
    if (!layout) return budgetError(mesh, a, options, layout.error(), progress);
    a.layout = std::move(*layout);
    if (report) {
      report->width = a.layout.width;
      report->height = a.layout.height;
      report->packing_efficiency = a.layout.packing_efficiency;
    }
  }
  Result<SampledImage> sampled = makeError(ErrorCode::Internal, "not sampled");
  {
    StageClock clock(report, progress, "sample");
    sampled = sample(mesh, a.charts, a.atlas, a.layout, options.sample, progress);
    if (!sampled) return budgetError(mesh, a, options, sampled.error(), progress);
  }
  {
    StageClock clock(report, progress, "zipper");
    zippered = zipper(mesh, a.topology, a.charts, *sampled, options.zipper, progress);
    if (!zippered) return budgetError(mesh, a, options, zippered.error(), progress);
    if (report) {
      report->cut_node_samples = zippered->cut_node_samples;
      report->unified_samples = zippered->unified_samples;
    }
  }
  if (options.optimize_enabled) {
    StageClock clock(report, progress, "optimize");
    zippered = optimize(mesh, *zippered, options.optimize, report ? &report->optimize : nullptr, progress);
  }

  GeometryImage image = std::move(zippered->image);
  image.chart_count = uint32_t(a.charts.charts.size());
  image.source = mesh.source;
  image.attributes["options"] = describeOptions(options);
  if (report) report->reconstruction = measureReconstruction(image);
  return image;
}

}  // namespace mcgim
