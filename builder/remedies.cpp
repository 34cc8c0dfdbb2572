// The recovery policy of the builder (§4.4–4.5): the remedies and the one loop that dispatches on them.
#include "remedies.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_map>
#include <utility>

#include "union_find.h"

namespace mcgim::detail {

StageClock::StageClock(BuildReport* report, Progress& progress, const char* name) : report_(report), name_(name) {
  progress.stage(name);
  progress.update(0);
  start_ = std::chrono::steady_clock::now();
}

StageClock::~StageClock() {
  if (!report_) return;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  auto it =
      std::find_if(report_->times.begin(), report_->times.end(), [&](const StageTime& t) { return t.stage == name_; });
  if (it != report_->times.end())
    it->seconds += s;  // a stage run again (enlarged charts) adds up
  else
    report_->times.push_back({name_, s});
}

namespace {

// §4.4 "some discretized charts could become annuli for coarse samplings": the charts a Budget error of
// sample or zipper names get a larger scale (at least kEnlargeGrowth times, and enough for kMinChartSamples
// expected samples) and the atlas is packed again, up to kMaxEnlargements times. False when the error names
// no chart or the enlargements are used up.
constexpr int kMaxEnlargements = 12;
// All remedies of one packSampleZipper together make at most this many pack → sample → zipper attempts (a
// count, not a time, so whether a build succeeds never depends on the machine's speed); then the error left
// goes to the budget search.
constexpr int kMaxAttempts = 24;
constexpr double kEnlargeGrowth = 1.25;
constexpr double kMinChartSamples = 16;

bool enlargeCharts(const Error& error, const Atlas& atlas, const Layout& layout, int& enlargements,
                   std::vector<double>& chart_scale) {
  if (error.code != ErrorCode::Budget || error.remedy != Error::Remedy::Enlarge || error.charts.empty() ||
      enlargements >= kMaxEnlargements)
    return false;
  if (chart_scale.empty()) chart_scale.assign(atlas.charts.size(), 1.0);
  for (uint32_t c : error.charts) {
    if (c >= chart_scale.size()) return false;
    if (c >= layout.placements.size()) return false;
    const double s = layout.placements[c].scale;  // the common scale times chart_scale[c] (pack)
    const double expected = atlas.charts[c].uv_area * s * s;
    double growth = kEnlargeGrowth;
    if (expected > 0 && expected < kMinChartSamples) growth = std::max(growth, std::sqrt(kMinChartSamples / expected));
    chart_scale[c] *= growth;
  }
  ++enlargements;
  return true;
}

// A chart whose parametrization nearly touches itself is sampled across the gap at any scale (zipper then
// matches a cut-path to the wrong part of its boundary): such charts are split, each by a new seed at its face
// farthest from its seed, and regrown from their two seeds (§4.1 phase 1), up to Recovery::max_splits times.
Charts splitCharts(const Mesh& mesh, const Topology& topology, const Charts& charts, const std::vector<uint32_t>& which,
                   const ChartifyOptions& options) {
  auto centroid = [&](uint32_t f) {
    const Face& t = mesh.faces[f];
    return (mesh.positions[t[0]] + mesh.positions[t[1]] + mesh.positions[t[2]]) * (1.0 / 3.0);
  };
  std::vector<uint32_t> seeds;
  for (const Chart& c : charts.charts) seeds.push_back(c.seed_face);
  for (uint32_t c : which) {
    if (c >= charts.charts.size()) continue;
    const Chart& chart = charts.charts[c];
    const Vec3 seed = centroid(chart.seed_face);
    uint32_t far = chart.seed_face;
    double far_d = -1;
    for (uint32_t f : chart.faces)
      if (double d = length2(centroid(f) - seed); d > far_d) {
        far_d = d;
        far = f;
      }
    if (std::find(seeds.begin(), seeds.end(), far) == seeds.end()) seeds.push_back(far);
  }
  // Only the split charts and their neighbours are regrown (§4.1 phase 1 over their faces: the neighbours'
  // boundaries move with the new charts; regrowing the split charts alone keeps poor cuts); the other charts
  // keep their faces, so parametrize's cache keeps their maps.
  std::vector<uint8_t> regrow(charts.charts.size(), 0);
  for (uint32_t c : which)
    if (c < charts.charts.size()) {
      regrow[c] = 1;
      for (uint32_t f : charts.charts[c].faces)
        for (uint32_t h = 3 * f; h < 3 * f + 3; ++h)
          if (uint32_t t = topology.twin[h]; t != Topology::kNone) regrow[charts.face_chart[Topology::face(t)]] = 1;
    }
  std::vector<uint32_t> fixed = charts.face_chart;
  for (uint32_t f = 0; f < fixed.size(); ++f)
    if (regrow[fixed[f]]) fixed[f] = CutPath::kNoChart;
  Charts split = regrowCharts(mesh, topology, seeds, fixed, options);
  // The Lloyd iterations that made the seeds are the ones to report.
  split.iterations = charts.iterations;
  split.bootstrap_iterations = charts.bootstrap_iterations;
  split.converged = charts.converged;
  split.cycled = charts.cycled;
  split.capped = charts.capped;
  split.smoothed_faces += charts.smoothed_faces;  // moves summed over the partitions this build made
  return split;
}

// One pack → sample → zipper attempt with `pack_options` (`packed`: its layout, already packed). On success or
// failure after packing, a.layout holds the layout packed.
Result<ZipperedImage> attempt(const Mesh& mesh, const BuildOptions& options, BuildArtifacts& a,
                              const PackOptions& pack_options, BuildReport* report, Progress& progress,
                              std::optional<Layout> packed) {
  if (packed) {
    a.layout = std::move(*packed);
  } else {
    StageClock clock(report, progress, "pack");
    auto result = pack(mesh, a.charts, a.atlas, pack_options, progress);
    if (!result) return result.error();
    a.layout = std::move(*result);
  }
  Result<SampledImage> sampled = makeError(ErrorCode::Internal, "not sampled");
  {
    StageClock clock(report, progress, "sample");
    sampled = sample(mesh, a.charts, a.atlas, a.layout, options.sample, progress);
  }
  if (!sampled) return sampled.error();
  StageClock clock(report, progress, "zipper");
  return zipper(mesh, a.topology, a.charts, *sampled, options.zipper, progress);
}

// Cancelled once `deadline` passes or `inner` is: stages in flight stop (pack's walk polls it), and
// packSampleZipper takes no further remedy.
class DeadlineProgress : public Progress {
 public:
  DeadlineProgress(const Progress& inner, std::chrono::steady_clock::time_point deadline)
      : inner_(inner), deadline_(deadline) {}
  bool cancelled() const override { return inner_.cancelled() || std::chrono::steady_clock::now() > deadline_; }

 private:
  const Progress& inner_;
  std::chrono::steady_clock::time_point deadline_;
};

// Whether pack → sample → zipper (with enlarged charts) succeed at `budget`, the stages a budget decides; none
// when `progress` was cancelled before the answer. `a`'s layout is overwritten (its charts and atlas stay: no
// splits here).
std::optional<bool> budgetWorks(const Mesh& mesh, BuildArtifacts& a, const BuildOptions& options, size_t budget,
                                Progress& progress) {
  Recovery enlarge_only;
  enlarge_only.accept_far_moves = false;
  enlarge_only.restart = [&](const BuildArtifacts&, double) {
    PackOptions po = options.pack;
    po.budget = budget;
    po.start_scale_hint = 0;  // found at another budget
    return po;
  };
  ParamCache maps;
  RecoveryReport recovered;
  const bool works = bool(packSampleZipper(mesh, options, enlarge_only, a, maps, recovered, nullptr, progress));
  if (!works && progress.cancelled()) return std::nullopt;
  return works;
}

// A Budget error of pack, sample or zipper, completed with the smallest budget that gets through all three:
// budgets grow by kBudgetGrowth from the one given until one works, then bisection between the last that
// failed and the first that worked (budgets need not be monotone, so it is the smallest found this way). The
// search stops, the budget in flight too, budget_search_seconds after the build began, or kMinSearchShare of
// that after the search began when the remedies before it took longer.
Error budgetError(const Mesh& mesh, const BuildArtifacts& a, const BuildOptions& options,
                  std::chrono::steady_clock::time_point build_start, const Error& error, Progress& progress) {
  if (error.code != ErrorCode::Budget) return error;
  const std::string source = mesh.source.empty() ? std::string() : mesh.source + ": ";
  std::string head = source + error.message;
  if (error.remedy == Error::Remedy::Final || !(options.budget_search_seconds > 0))
    return makeError(ErrorCode::Budget, head);
  constexpr double kBudgetGrowth = 1.5;
  constexpr int kMaxGrowth = 10;  // up to 57 times the budget asked for
  constexpr double kMinSearchShare = 0.25;
  const auto now = std::chrono::steady_clock::now();
  const auto seconds = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(options.budget_search_seconds));
  const auto deadline =
      std::max(build_start + seconds,
               now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(seconds * kMinSearchShare));
  DeadlineProgress bounded(progress, deadline);
  progress.stage("budget search");
  BuildArtifacts work = a;  // every budget's layout
  size_t failed = options.pack.budget, works = 0;
  bool stopped = false;  // a budget's answer cut short
  for (int i = 0; i < kMaxGrowth && works == 0 && !stopped; ++i) {
    progress.update(double(i) / kMaxGrowth);
    size_t next = std::max(failed + 1, size_t(std::ceil(double(failed) * kBudgetGrowth)));
    const std::optional<bool> answer = budgetWorks(mesh, work, options, next, bounded);
    stopped = !answer;
    if (answer) (*answer ? works : failed) = next;
  }
  const std::string bound =
      "search stopped " +
      std::to_string(int(std::ceil(std::chrono::duration<double>(deadline - build_start).count()))) +
      " s after the build began";
  if (works == 0 && failed == options.pack.budget)
    return makeError(ErrorCode::Budget, head + "; no larger budget answered (" + bound + ")");
  if (works == 0)
    return makeError(ErrorCode::Budget, head + "; no budget up to " + std::to_string(failed) + " works" +
                                            (stopped ? " (" + bound + ")" : ""));
  while (works - failed > 1 && !stopped) {
    size_t mid = failed + (works - failed) / 2;
    const std::optional<bool> answer = budgetWorks(mesh, work, options, mid, bounded);
    stopped = !answer;
    if (answer) (*answer ? works : failed) = mid;
  }
  // pack's own suggestion (when it made one) is replaced by the end-to-end figure.
  return makeBudgetError(source + withoutSmallestBudget(error), works);
}

}  // namespace

// §4.4 samples a mesh hole only as finely as its charts: a hole whose boundary loop gets a few samples (a
// missing face at about one sample per face: 2–6 measured) closes or pinches when zippered, and a larger
// budget helps only as much as it refines everything. The charts around such a loop get a larger scale
// before packing, so that each boundary loop is expected to get kMinLoopSamples samples: its length in uv
// times the common scale predicted at kPredictedPackingEfficiency. Empty when every loop has enough: such
// meshes pack at the common scale.
constexpr double kMinLoopSamples = 12;
constexpr double kMaxLoopScale = 16;

std::vector<double> smallHoleChartScale(const Mesh& mesh, const Topology& topology, const Charts& charts,
                                        const Atlas& atlas, size_t budget) {
  double uv_area = 0;
  for (const ChartParam& p : atlas.charts) uv_area += p.uv_area;
  if (!(uv_area > 0) || atlas.charts.size() != charts.charts.size()) return {};
  const double scale = std::sqrt(kPredictedPackingEfficiency * double(budget) / uv_area);
  std::vector<uint32_t> local(mesh.faces.size(), 0);  // the face's index in its chart
  for (const Chart& c : charts.charts)
    for (size_t i = 0; i < c.faces.size(); ++i) local[c.faces[i]] = uint32_t(i);
  UnionFind loops(mesh.positions.size());
  for (size_t h = 0; h < topology.twin.size(); ++h)
    if (topology.twin[h] == Topology::kNone) loops.unite(mesh.faces[h / 3][h % 3], mesh.faces[h / 3][(h + 1) % 3]);
  std::unordered_map<uint32_t, double> samples;  // per loop (its smallest vertex): expected samples along it
  for (size_t h = 0; h < topology.twin.size(); ++h) {
    if (topology.twin[h] != Topology::kNone) continue;
    const uint32_t f = uint32_t(h / 3), k = uint32_t(h % 3);
    const ChartParam& p = atlas.charts[charts.face_chart[f]];
    const Face& t = p.faces[local[f]];
    const Vec2 e = p.uv[t[(k + 1) % 3]] - p.uv[t[k]];
    samples[loops.find(mesh.faces[f][k])] += std::hypot(e.x, e.y) * scale;
  }
  std::vector<double> m(charts.charts.size(), 1.0);
  bool any = false;
  for (size_t h = 0; h < topology.twin.size(); ++h) {
    if (topology.twin[h] != Topology::kNone) continue;
    const uint32_t f = uint32_t(h / 3);
    const double n = samples[loops.find(mesh.faces[f][h % 3])];
    if (!(n > 0) || n >= kMinLoopSamples) continue;
    double& mc = m[charts.face_chart[f]];
    mc = std::max(mc, std::min(kMaxLoopScale, kMinLoopSamples / n));
    any = true;
  }
  return any ? m : std::vector<double>{};
}

Result<ZipperedImage> packSampleZipper(const Mesh& mesh, const BuildOptions& options, const Recovery& recovery,
                                       BuildArtifacts& a, ParamCache& maps, RecoveryReport& recovered,
                                       BuildReport* report, Progress& progress, std::optional<Layout> packed) {
  BuildOptions current = options;  // zipper.max_move_spacings = 0 once the far moves are accepted
  int splits = 0, enlargements = 0, attempts = 0;
  double last_scale = 0;
  std::string last_error;  // an error that comes back unchanged after an enlargement is not one of coarseness
  recovered.pack = recovery.restart(a, last_scale);
  for (;;) {
    if (!recovered.pack.chart_scale.empty()) packed.reset();  // packed without the enlargement
    auto zippered = attempt(mesh, current, a, recovered.pack, report, progress, std::exchange(packed, std::nullopt));
    if (zippered) return zippered;
    const Error e = zippered.error();
    if (progress.cancelled()) return e;
    const bool repeated = e.message == std::exchange(last_error, e.message);
    const bool attempts_left = ++attempts < kMaxAttempts;
    if (attempts_left && e.remedy == Error::Remedy::Enlarge && !repeated &&
        enlargeCharts(e, a.atlas, a.layout, enlargements, recovered.pack.chart_scale)) {
      recovered.pack.start_scale_hint = a.layout.scale;  // §4.4 annuli: the named charts larger, pack again
      continue;
    }
    last_scale = a.layout.scale;  // the next attempt packs at about the scale this one did
    const bool split = e.code == ErrorCode::Budget && e.remedy == Error::Remedy::Split;
    if (attempts_left && split &&
        splits < recovery.max_splits) {  // sampled across a uv gap: split, parametrize again (§4.1–4.2)
      ++splits;
      {
        StageClock clock(report, progress, "chartify");
        const size_t before = a.charts.charts.size();
        a.charts = splitCharts(mesh, a.topology, a.charts, e.charts, options.chartify);
        recovered.split_charts += a.charts.charts.size() - std::min(before, a.charts.charts.size());
      }
      {
        StageClock clock(report, progress, "parametrize");
        a.atlas = parametrize(mesh, a.charts, options.parametrize, progress, &maps);
      }
    } else if (attempts_left && split && recovery.accept_far_moves && !recovered.far_moves_accepted) {
      // Splitting did not help: the image is still watertight. The same charts are packed again with the
      // enlargements made so far (restarting them would repeat the attempts that led here).
      current.zipper.max_move_spacings = 0;
      recovered.far_moves_accepted = true;
      last_error.clear();
      continue;
    } else if (!recovery.search_budget) {
      return e;
    } else {
      BuildOptions failed = current;
      failed.pack = recovered.pack;
      return budgetError(mesh, a, failed, recovery.build_start, e, progress);
    }
    enlargements = 0;
    last_error.clear();
    recovered.pack = recovery.restart(a, last_scale);
  }
}

size_t enlargedCharts(const std::vector<double>& chart_scale) {
  return size_t(std::count_if(chart_scale.begin(), chart_scale.end(), [](double x) { return x > 1; }));
}

}  // namespace mcgim::detail
