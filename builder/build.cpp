// The builder pipeline (§4): each stage a pure function of the previous stages' outputs.
#include "build.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>
#include <unordered_map>
#include <utility>

#include "metrics.h"
#include "union_find.h"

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
      auto it = std::find_if(report_->times.begin(), report_->times.end(),
                             [&](const StageTime& t) { return t.stage == name_; });
      if (it != report_->times.end()) it->seconds += s;  // a stage run again (enlarged charts) adds up
      else report_->times.push_back({name_, s});
    }
  }

 private:
  BuildReport* report_;
  const char* name_;
  std::chrono::steady_clock::time_point start_;
};

bool budgetWorks(const Mesh& mesh, const BuildArtifacts& a, const BuildOptions& options, size_t budget);

// A Budget error of pack, sample or zipper, completed with the smallest budget that gets through all three:
// budgets grow by kBudgetGrowth from the one given until one works, then bisection between the last that
// failed and the first that worked (budgets need not be monotone, so it is the smallest found this way).
Error budgetError(const Mesh& mesh, const BuildArtifacts& a, const BuildOptions& options, Error error,
                  std::chrono::steady_clock::time_point build_start, Progress& progress) {
  if (error.code != ErrorCode::Budget) return error;
  std::string head = (mesh.source.empty() ? std::string() : mesh.source + ": ") + error.message;
  if (error.remedy == Error::Remedy::Final || !(options.budget_search_seconds > 0))
    return makeError(ErrorCode::Budget, head);
  constexpr double kBudgetGrowth = 1.5;
  constexpr int kMaxGrowth = 10;  // up to 57 times the budget asked for
  // The search ends budget_search_seconds after the build began: a bound on the whole command.
  const double seconds = options.budget_search_seconds;
  const auto deadline = build_start + std::chrono::duration<double>(seconds);
  auto late = [&] { return std::chrono::steady_clock::now() > deadline; };
  progress.stage("budget search");
  size_t failed = options.pack.budget, works = 0;
  for (int i = 0; i < kMaxGrowth && works == 0 && !progress.cancelled() && !late(); ++i) {
    progress.update(double(i) / kMaxGrowth);
    size_t next = std::max(failed + 1, size_t(std::ceil(double(failed) * kBudgetGrowth)));
    if (budgetWorks(mesh, a, options, next)) works = next;
    else failed = next;
  }
  const std::string bound = std::to_string(int(std::ceil(seconds))) + " s after the build began";
  if (works == 0 && failed == options.pack.budget)
    return makeError(ErrorCode::Budget, head + "; no larger budget tried (the search ends " + bound + ")");
  if (works == 0)
    return makeError(ErrorCode::Budget, head + "; no budget up to " + std::to_string(failed) + " works" +
                                            (late() ? " (search stopped " + bound + ")" : ""));
  while (works - failed > 1 && !progress.cancelled() && !late()) {
    size_t mid = failed + (works - failed) / 2;
    if (budgetWorks(mesh, a, options, mid)) works = mid;
    else failed = mid;
  }
  // pack's own suggestion (when it made one) is replaced by the end-to-end figure.
  if (size_t cut = head.find("; the smallest budget"); cut != std::string::npos) head.resize(cut);
  return makeError(ErrorCode::Budget, head + "; the smallest budget that fits is " + std::to_string(works));
}

// §4.4 "some discretized charts could become annuli for coarse samplings": the charts a Budget error of
// sample or zipper names get a larger scale (at least kEnlargeGrowth times, and enough for kMinChartSamples
// expected samples) and the atlas is packed again, up to kMaxEnlargements times. False when the error names
// no chart or the enlargements are used up.
constexpr int kMaxEnlargements = 12;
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

// §4.4 samples a mesh hole only as finely as its charts: a hole whose boundary loop gets a few samples (a
// missing face at about one sample per face: 2–6 measured) closes or pinches when zippered, and a larger
// budget helps only as much as it refines everything. The charts around such a loop get a larger scale
// before packing, so that each boundary loop is expected to get kMinLoopSamples samples: its length in uv
// times the common scale predicted at kPredictedPacking efficiency. Empty when every loop has enough: such
// meshes pack as before.
constexpr double kMinLoopSamples = 12;
constexpr double kPredictedPacking = 0.75;
constexpr double kMaxLoopScale = 16;

std::vector<double> smallHoleChartScale(const Mesh& mesh, const Topology& topology, const Charts& charts,
                                        const Atlas& atlas, size_t budget) {
  double uv_area = 0;
  for (const ChartParam& p : atlas.charts) uv_area += p.uv_area;
  if (!(uv_area > 0) || atlas.charts.size() != charts.charts.size()) return {};
  const double scale = std::sqrt(kPredictedPacking * double(budget) / uv_area);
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

// pack → sample → zipper (§4.3–4.5) with `pack_options`, whose chart_scale enlargeCharts grows on the way,
// until an error comes back word for word after an enlargement (the relative scales cannot change a chart
// that dominates the atlas, and a pinch at a sharp corner is not one of coarseness).
// On success `layout` holds the layout zippered; otherwise the last attempt's error. `packed`: the first pack's
// result when it is already known (chooseSeed packed these charts with pack_options).
Result<ZipperedImage> packSampleZipper(const Mesh& mesh, const BuildArtifacts& a, const BuildOptions& options,
                                       PackOptions& pack_options, Layout& layout, BuildReport* report,
                                       Progress& progress, std::optional<Layout> packed = std::nullopt) {
  std::string last_error;  // an error that comes back unchanged after an enlargement is not one of coarseness
  for (int enlargements = 0;;) {
    if (packed) {
      layout = std::move(*std::exchange(packed, std::nullopt));
    } else {
      StageClock clock(report, progress, "pack");
      auto result = pack(mesh, a.charts, a.atlas, pack_options, progress);
      if (!result) return result.error();
      layout = std::move(*result);
    }
    Result<SampledImage> sampled = makeError(ErrorCode::Internal, "not sampled");
    {
      StageClock clock(report, progress, "sample");
      sampled = sample(mesh, a.charts, a.atlas, layout, options.sample, progress);
    }
    if (!sampled) {
      if (sampled.error().message != std::exchange(last_error, sampled.error().message) &&
          enlargeCharts(sampled.error(), a.atlas, layout, enlargements, pack_options.chart_scale)) {
        pack_options.start_scale_hint = layout.scale;
        continue;
      }
      return sampled.error();
    }
    Result<ZipperedImage> zippered = makeError(ErrorCode::Internal, "not zippered");
    {
      StageClock clock(report, progress, "zipper");
      zippered = zipper(mesh, a.topology, a.charts, *sampled, options.zipper, progress);
    }
    if (zippered || zippered.error().message == std::exchange(last_error, zippered.error().message) ||
        !enlargeCharts(zippered.error(), a.atlas, layout, enlargements, pack_options.chart_scale))
      return zippered;
    pack_options.start_scale_hint = layout.scale;
  }
}

// Whether pack → sample → zipper (with enlarged charts) succeed at `budget`, the stages a budget decides.
bool budgetWorks(const Mesh& mesh, const BuildArtifacts& a, const BuildOptions& options, size_t budget) {
  PackOptions po = options.pack;
  po.budget = budget;
  po.start_scale_hint = 0;  // found at another budget
  Layout layout;
  return bool(packSampleZipper(mesh, a, options, po, layout, nullptr, nullProgress()));
}

// A chart whose parametrization nearly touches itself is sampled across the gap at any scale (zipper then
// matches a cut-path to the wrong part of its boundary): such charts are split, each by a new seed at its face
// farthest from its seed, and regrown from their two seeds (§4.1 phase 1), up to kMaxSplits times.
constexpr int kMaxSplits = 4;
// The budgets a coarse level tries fall by this fraction each (BuildOptions::coarse_budget_tries).
constexpr double kCoarseBudgetStep = 0.03;

Charts splitCharts(const Mesh& mesh, const Topology& topology, const Charts& charts,
                   const std::vector<uint32_t>& which, const ChartifyOptions& options) {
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
  // boundaries move with the new charts; regrowing the split charts alone kept a poor cut, horse 16K/10
  // 66.5 dB); the other charts keep their faces, so parametrize's cache keeps their maps.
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

}  // namespace

SeedChoice chooseSeed(const Mesh& mesh, const Topology& topology, const BuildOptions& options, Progress& progress) {
  SeedChoice best;
  for (int k = 0; k < std::max(1, options.seed_tries) && !progress.cancelled(); ++k) {
    SeedChoice c;
    ChartifyOptions co = options.chartify;
    co.seed = c.seed = options.chartify.seed + uint64_t(k);
    c.charts = chartify(mesh, topology, co, progress);
    c.atlas = parametrize(mesh, c.charts, options.parametrize, progress, &c.maps);
    SeedTry t{co.seed, 0, 0};
    if (auto packed = pack(mesh, c.charts, c.atlas, options.pack, progress)) {
      t.defined_samples = packed->defined_samples;
      t.packing_efficiency = packed->packing_efficiency;
      c.layout = std::move(*packed);
    }
    best.tries.push_back(t);
    const size_t best_defined = best.layout ? best.layout->defined_samples : 0;
    if (k == 0 || t.defined_samples > best_defined) {
      c.tries = std::move(best.tries);
      best = std::move(c);
    }
  }
  return best;
}

std::string describeOptions(const BuildOptions& o) {
  std::ostringstream s;
  s << "charts=" << o.chartify.charts << " lambda=" << o.chartify.lambda << " seed=" << o.chartify.seed
    << " budget=" << o.pack.budget << " orientations=" << o.pack.orientations << " max_aspect=" << o.pack.max_aspect
    << " optimize=" << (o.optimize_enabled ? 1 : 0);
  return s.str();
}

namespace {

// build(), also returning the pack options of the image built (its charts' enlargements).
Result<GeometryImage> buildFinest(const Mesh& mesh, const BuildOptions& options, Progress& progress,
                                  BuildReport* report, BuildArtifacts& a, PackOptions& final_pack) {
  if (mesh.faces.empty()) return makeError(ErrorCode::BadInput, mesh.source + ": the mesh has no faces");
  const auto build_start = std::chrono::steady_clock::now();

  ChartifyOptions chartify_options = options.chartify;
  ParamCache maps;  // the charts a split leaves unchanged keep their maps
  std::optional<Atlas> first_atlas;    // the winning seed's, from chooseSeed
  std::optional<Layout> first_layout;
  if (options.seed_tries > 1) {
    SeedChoice choice;
    {
      StageClock clock(report, progress, "seeds");
      a.topology = buildTopology(mesh);
      choice = chooseSeed(mesh, a.topology, options, progress);
    }
    chartify_options.seed = choice.seed;
    a.charts = std::move(choice.charts);
    first_atlas = std::move(choice.atlas);
    first_layout = std::move(choice.layout);
    maps = std::move(choice.maps);
    if (report) report->seed_tries = std::move(choice.tries);
  } else {
    StageClock clock(report, progress, "chartify");
    a.topology = buildTopology(mesh);
    a.charts = chartify(mesh, a.topology, chartify_options, progress);
  }
  if (report) report->seed = chartify_options.seed;
  Result<ZipperedImage> zippered = makeError(ErrorCode::Internal, "not zippered");
  PackOptions pack_options = options.pack;  // chart_scale grown by enlargeCharts
  size_t split_charts = 0;
  double previous_scale = 0;
  for (int splits = 0;; ++splits) {
    if (first_atlas) {
      a.atlas = std::move(*std::exchange(first_atlas, std::nullopt));
    } else {
      StageClock clock(report, progress, "parametrize");
      a.atlas = parametrize(mesh, a.charts, options.parametrize, progress, &maps);
    }
    pack_options = options.pack;
    pack_options.start_scale_hint = previous_scale;
    if (pack_options.chart_scale.empty())
      pack_options.chart_scale = smallHoleChartScale(mesh, a.topology, a.charts, a.atlas, pack_options.budget);
    if (!pack_options.chart_scale.empty()) first_layout.reset();  // chooseSeed packed without the enlargement
    zippered = packSampleZipper(mesh, a, options, pack_options, a.layout, report, progress,
                                std::exchange(first_layout, std::nullopt));
    if (zippered) break;
    previous_scale = a.layout.scale;  // the split charts pack at about the scale these did
    const Error e = zippered.error();  // a copy: zippered is reassigned below
    const bool split = e.code == ErrorCode::Budget && e.remedy == Error::Remedy::Split;
    if (split && splits < kMaxSplits) {
      StageClock clock(report, progress, "chartify");
      const size_t before = a.charts.charts.size();
      a.charts = splitCharts(mesh, a.topology, a.charts, e.charts, chartify_options);
      split_charts += a.charts.charts.size() - std::min(before, a.charts.charts.size());
      continue;
    }
    if (split) {
      // Splitting did not help: the far moves are accepted (the image is still watertight), and reported.
      BuildOptions accept = options;
      accept.zipper.max_move_spacings = 0;
      pack_options = options.pack;
      pack_options.start_scale_hint = previous_scale;
      if (pack_options.chart_scale.empty())
        pack_options.chart_scale = smallHoleChartScale(mesh, a.topology, a.charts, a.atlas, pack_options.budget);
      zippered = packSampleZipper(mesh, a, accept, pack_options, a.layout, report, progress);
      if (report) report->far_moves_accepted = true;
      if (zippered) break;
    }
    BuildOptions failed = options;
    failed.pack = pack_options;
    return budgetError(mesh, a, failed, e, build_start, progress);
  }
  if (report) {
    report->chartify = measureCharts(a.charts);
    report->split_charts = split_charts;
    report->reused_maps = maps.hits;
    report->stretch_efficiency = a.atlas.stretch_efficiency;
    report->flipped_triangles = a.atlas.flipped_triangles;
    report->param_repairs = a.atlas.repairs;
    report->width = a.layout.width;
    report->height = a.layout.height;
    report->packing_efficiency = a.layout.packing_efficiency;
    report->walk_packing_efficiency = a.layout.walk_packing_efficiency;
    report->grown_charts = a.layout.grown_charts;
    report->packed_stretch_efficiency = a.layout.stretch_efficiency;
    report->cut_node_samples = zippered->cut_node_samples;
    report->unified_samples = zippered->unified_samples;
    const std::vector<double>& m = pack_options.chart_scale;
    report->enlarged_charts = size_t(std::count_if(m.begin(), m.end(), [](double x) { return x > 1; }));
    report->largest_chart_scale = m.empty() ? 1.0 : *std::max_element(m.begin(), m.end());
  }
  if (options.optimize_enabled) {
    StageClock clock(report, progress, "optimize");
    zippered = optimize(mesh, *zippered, options.optimize, report ? &report->optimize : nullptr, progress);
  }

  GeometryImage image = std::move(zippered->image);
  image.chart_count = uint32_t(a.charts.charts.size());
  image.source = mesh.source;
  BuildOptions built = options;  // the header names the seed built, so the MCGIM can be rebuilt from it
  built.chartify.seed = chartify_options.seed;
  built.seed_tries = 1;
  image.attributes["options"] = describeOptions(built);
  if (report) report->reconstruction = measureReconstruction(image);
  final_pack = pack_options;
  return image;
}

// FNV-1a of the face → chart map: equal in every level of one chain.
std::string chartsId(const Charts& charts) {
  uint64_t h = 1469598103934665603ull;
  for (uint32_t c : charts.face_chart)
    for (int k = 0; k < 4; ++k) {
      h ^= (c >> (8 * k)) & 0xFF;
      h *= 1099511628211ull;
    }
  char text[17];
  std::snprintf(text, sizeof(text), "%016llx", static_cast<unsigned long long>(h));
  return text;
}

// A coarser level with level 0's charts and atlas (`a`): packed under `budget`, lowered until the image has
// at most `max_defined` defined samples; `chart_scale` are level 0's enlargements.
Result<GeometryImage> buildCoarser(const Mesh& mesh, const BuildArtifacts& a, const BuildOptions& options,
                                   const std::vector<double>& chart_scale, size_t budget, size_t max_defined,
                                   double scale_hint, Progress& progress, LevelReport& level) {
  constexpr int kMaxTries = 4;
  Result<ZipperedImage> zippered = makeError(ErrorCode::Internal, "not zippered");
  PackOptions po;
  for (int t = 0; t < kMaxTries; ++t) {
    po = options.pack;
    po.budget = budget;
    po.start_scale_hint = scale_hint;
    // Level 0's enlargements, and those this budget's small holes need; both attempts below start from them.
    std::vector<double> start = chart_scale;
    const std::vector<double> holes = smallHoleChartScale(mesh, a.topology, a.charts, a.atlas, budget);
    if (start.empty())
      start = holes;
    else
      for (size_t c = 0; c < holes.size() && c < start.size(); ++c) start[c] = std::max(start[c], holes[c]);
    po.chart_scale = start;
    Layout layout;
    zippered = packSampleZipper(mesh, a, options, po, layout, nullptr, progress);
    level.far_moves_accepted = false;
    if (!zippered && zippered.error().code == ErrorCode::Budget && zippered.error().remedy == Error::Remedy::Split) {
      // A split would change the charts every level shares: the far moves are accepted instead.
      BuildOptions accept = options;
      accept.zipper.max_move_spacings = 0;
      po.chart_scale = start;
      zippered = packSampleZipper(mesh, a, accept, po, layout, nullptr, progress);
      level.far_moves_accepted = true;
    }
    if (!zippered) return zippered.error();
    level.width = layout.width;
    level.height = layout.height;
    level.scale = layout.scale;
    const size_t defined = countDefined(zippered->image);
    if (defined <= max_defined) break;
    if (t + 1 == kMaxTries)
      return makeError(ErrorCode::Budget, std::to_string(defined) + " defined samples at budget " +
                                              std::to_string(budget) + ", more than a quarter of the finer level's");
    const double shrink = double(max_defined) / double(defined) * 0.99;
    budget = std::min(budget - 1, size_t(double(budget) * shrink));
    scale_hint = layout.scale * std::sqrt(shrink);
  }
  level.budget = budget;
  level.enlarged_charts =
      size_t(std::count_if(po.chart_scale.begin(), po.chart_scale.end(), [](double x) { return x > 1; }));
  OptimizeOptions oo = options.optimize;
  oo.outer_iterations = options.coarse_outer_iterations;
  if (options.optimize_enabled) zippered = optimize(mesh, *zippered, oo, nullptr, progress);
  GeometryImage image = std::move(zippered->image);
  image.chart_count = uint32_t(a.charts.charts.size());
  image.source = mesh.source;
  BuildOptions built = options;
  built.pack.budget = budget;
  built.seed_tries = 1;
  image.attributes["options"] = describeOptions(built);
  return image;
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

}  // namespace

Result<GeometryImage> build(const Mesh& mesh, const BuildOptions& options, Progress& progress, BuildReport* report,
                            BuildArtifacts* artifacts) {
  BuildArtifacts local;
  PackOptions final_pack;
  return buildFinest(mesh, options, progress, report, artifacts ? *artifacts : local, final_pack);
}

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

Result<std::vector<GeometryImage>> buildLevels(const Mesh& mesh, const BuildOptions& options, Progress& progress,
                                               BuildReport* report, BuildArtifacts* artifacts) {
  if (options.levels < 0 || options.levels > int(kMaxLevels))
    return makeError(ErrorCode::BadUsage, "levels must be 0 (automatic) to " + std::to_string(kMaxLevels));
  BuildArtifacts local;
  BuildArtifacts& a = artifacts ? *artifacts : local;
  PackOptions final_pack;
  auto start = std::chrono::steady_clock::now();
  auto finest = buildFinest(mesh, options, progress, report, a, final_pack);
  if (!finest) return finest.error();
  std::vector<GeometryImage> levels;
  levels.push_back(std::move(*finest));
  std::vector<LevelReport> reports;
  reports.push_back(describeLevel(levels[0], options.pack.budget));
  reports[0].enlarged_charts = report ? report->enlarged_charts : 0;
  reports[0].far_moves_accepted = report && report->far_moves_accepted;
  reports[0].scale = a.layout.scale;
  const std::string id = chartsId(a.charts);
  const bool automatic = options.levels == 0;
  std::string chain_end;
  auto measure = [&](size_t k) {
    if (options.level_error_samples == 0) return;
    progress.stage("level error");
    levels[k].error = measureSourceError(mesh, levels[k], options.level_error_samples);
    reports[k].error = levels[k].error;
  };
  auto seconds = [](std::chrono::steady_clock::time_point since) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
  };
  measure(0);
  reports[0].seconds = seconds(start);
  for (size_t k = 1; automatic ? k < kMaxLevels : k < size_t(options.levels); ++k) {
    const GeometryImage& finer = levels.back();
    const size_t finer_defined = reports.back().defined_samples;
    if (automatic && finer_defined <= kAutoCoarsestSamples) {
      chain_end = "level " + std::to_string(k - 1) + " has " + std::to_string(finer_defined) +
                  " defined samples, at most " + std::to_string(kAutoCoarsestSamples);
      break;
    }
    const auto level_start = std::chrono::steady_clock::now();
    progress.stage(("level " + std::to_string(k)).c_str());
    // A quarter of the samples at about half the scale: the walk starts near it (PackOptions::start_scale_hint).
    // Levels from 2 on (at most 1/16 of level 0's samples each) try coarse_budget_tries budgets and keep the
    // one of the lowest RMS error.
    const int tries = k >= 2 && options.level_error_samples > 0 ? std::max(1, options.coarse_budget_tries) : 1;
    std::optional<GeometryImage> best;
    LevelReport best_report;
    Error first_error = makeError(ErrorCode::Internal, "no level built");
    for (int t = 0; t < tries; ++t) {
      LevelReport r;
      const size_t budget = size_t(double(finer.size() / 4) * (1.0 - kCoarseBudgetStep * t));
      auto image =
          buildCoarser(mesh, a, options, final_pack.chart_scale, budget, finer_defined / 4,
                       reports.back().scale * 0.5 * std::sqrt(double(budget) / double(finer.size() / 4)), progress, r);
      if (!image) {
        if (t == 0) first_error = image.error();
        continue;
      }
      if (options.level_error_samples > 0) {
        progress.stage("level error");
        image->error = measureSourceError(mesh, *image, options.level_error_samples);
      }
      if (!best || image->error->rms < best->error->rms) {
        best = std::move(*image);
        best_report = r;
      }
    }
    if (!best) {
      const std::string why =
          "level " + std::to_string(k) + " (budget " + std::to_string(finer.size() / 4) + "): " + first_error.message;
      if (automatic) {
        chain_end = why;
        break;
      }
      return makeError(first_error.code, (mesh.source.empty() ? "" : mesh.source + ": ") + why);
    }
    levels.push_back(std::move(*best));
    LevelReport d = describeLevel(levels.back(), best_report.budget);
    d.enlarged_charts = best_report.enlarged_charts;
    d.scale = best_report.scale;
    d.far_moves_accepted = best_report.far_moves_accepted;
    d.error = levels.back().error;
    reports.push_back(d);
    reports[k].seconds = seconds(level_start);
  }
  if (automatic && chain_end.empty() && levels.size() == kMaxLevels)
    chain_end = std::to_string(kMaxLevels) + " levels, the most a file holds";
  for (GeometryImage& level : levels) level.attributes["charts_id"] = id;
  if (report) {
    report->levels = std::move(reports);
    report->chain_end = chain_end;
  }
  return levels;
}

}  // namespace mcgim
